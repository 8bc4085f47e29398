"""Fitness array -> parent indices, for the whole population in one numpy call each.

Every scheme is called as ``scheme(fitness, count, rng)`` and returns ``count``
indices in ``[0, len(fitness))``. Ties are broken towards the lower index, so
a result depends only on the fitness and the generator.
"""

from __future__ import annotations

import math

import numpy as np

from gaframe import GaframeError


def _ranks(fitness: np.ndarray) -> np.ndarray:
    """0 for the worst, N-1 for the best; equal fitness: the lower index ranks higher."""
    order = np.lexsort((-np.arange(len(fitness)), fitness))
    ranks = np.empty(len(fitness), dtype=np.int64)
    ranks[order] = np.arange(len(fitness))
    return ranks


def _draw(weights: np.ndarray, count: int, rng: np.random.Generator) -> np.ndarray:
    cumulative = np.cumsum(weights, dtype=np.float64)
    total = cumulative[-1]
    if not total > 0:
        return rng.integers(0, len(weights), size=count)
    picks = np.searchsorted(cumulative, rng.random(count) * total, side="right")
    return np.minimum(picks, len(weights) - 1)


class Roulette:
    """Fitness-proportionate: P(i) = f_i / sum(f). Needs fitness >= 0."""

    def __call__(self, fitness: np.ndarray, count: int, rng: np.random.Generator) -> np.ndarray:
        fitness = np.asarray(fitness, dtype=np.float64)
        if (fitness < 0).any():
            raise GaframeError("roulette selection needs non-negative fitness")
        return _draw(fitness, count, rng)


class Tournament:
    """Draw ``size`` individuals with replacement; the fittest wins."""

    def __init__(self, size: int = 3) -> None:
        if isinstance(size, bool) or not isinstance(size, int) or size < 1:
            raise GaframeError(f"tournament selection: size must be an integer >= 1, got {size!r}")
        self.size = size

    def __call__(self, fitness: np.ndarray, count: int, rng: np.random.Generator) -> np.ndarray:
        fitness = np.asarray(fitness, dtype=np.float64)
        entrants = rng.integers(0, len(fitness), size=(count, self.size))
        # argmax over ranks, not raw fitness: equal fitness goes to the lower index
        winner = np.argmax(_ranks(fitness)[entrants], axis=1)
        return entrants[np.arange(count), winner]


class Rank:
    """Linear ranking: P(rank r) = ((2 - s) + 2 (s - 1) r / (N - 1)) / N, worst r = 0."""

    def __init__(self, pressure: float = 2.0) -> None:
        if not 1.0 <= pressure <= 2.0:
            raise GaframeError(f"rank selection: pressure must be in [1, 2], got {pressure!r}")
        self.pressure = float(pressure)

    def __call__(self, fitness: np.ndarray, count: int, rng: np.random.Generator) -> np.ndarray:
        n = len(fitness)
        ranks = _ranks(np.asarray(fitness, dtype=np.float64))
        s = self.pressure
        weights = (2 - s) + 2 * (s - 1) * ranks / max(n - 1, 1)
        return _draw(weights, count, rng)


class Truncation:
    """Uniform among the best ceil(fraction * N) individuals."""

    def __init__(self, fraction: float = 0.5) -> None:
        if not 0 < fraction <= 1:
            raise GaframeError(f"truncation selection: fraction must be in (0, 1], got {fraction!r}")
        self.fraction = float(fraction)

    def __call__(self, fitness: np.ndarray, count: int, rng: np.random.Generator) -> np.ndarray:
        fitness = np.asarray(fitness, dtype=np.float64)
        keep = max(1, math.ceil(self.fraction * len(fitness)))
        best = np.argsort(-_ranks(fitness), kind="stable")[:keep]
        return best[rng.integers(0, keep, size=count)]
