"""Crossover and mutation over the whole population at once: no per-gene loops.

A crossover takes two (P, L) parent arrays and returns two children arrays;
each child bit comes from one parent at the same position. A mutation takes a
(P, L) array and returns a mutated copy.

Mutation rate semantics (both are registered; ``bitflip`` is the default):

- ``bitflip``: per bit. Each of the L bits flips independently with
  probability ``rate``; a child has ``rate * L`` flipped bits on average.
- ``entry``: per table entry. Each of the 2**n entries (its m*k bits) is
  replaced by a uniformly random action series with probability ``rate``;
  a redrawn entry may, by chance, equal the old one.
"""

from __future__ import annotations

import numpy as np

from gaframe import GaframeError, TableLayout


def _swap(a: np.ndarray, b: np.ndarray, take_b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Children where ``take_b`` marks the bits each child takes from the other parent."""
    return np.where(take_b, b, a), np.where(take_b, a, b)


class OnePoint:
    """One cut point c in [1, L): child 1 is a[:c] + b[c:], child 2 the reverse."""

    def __call__(self, a: np.ndarray, b: np.ndarray, rng: np.random.Generator):
        pairs, length = a.shape
        if length < 2 or pairs == 0:
            return a.copy(), b.copy()
        cut = rng.integers(1, length, size=pairs)
        return _swap(a, b, np.arange(length) >= cut[:, None])


class TwoPoint:
    """Two cut points c1 < c2: the children swap the bits in [c1, c2)."""

    def __call__(self, a: np.ndarray, b: np.ndarray, rng: np.random.Generator):
        pairs, length = a.shape
        if length < 2 or pairs == 0:
            return a.copy(), b.copy()
        cuts = np.sort(rng.integers(0, length + 1, size=(pairs, 2)), axis=1)
        positions = np.arange(length)
        return _swap(a, b, (positions >= cuts[:, :1]) & (positions < cuts[:, 1:]))


class Uniform:
    """Each bit position swaps between the children with ``swap_probability``."""

    def __init__(self, swap_probability: float = 0.5) -> None:
        if not 0 <= swap_probability <= 1:
            raise GaframeError(f"uniform crossover: swap_probability must be in [0, 1], got {swap_probability}")
        self.swap_probability = swap_probability

    def __call__(self, a: np.ndarray, b: np.ndarray, rng: np.random.Generator):
        return _swap(a, b, rng.random(a.shape, dtype=np.float32) < self.swap_probability)


class BitFlip:
    """Per-bit mutation: every bit flips with probability ``rate``."""

    def __call__(self, genomes: np.ndarray, rate: float, rng: np.random.Generator,
                 layout: TableLayout | None = None) -> np.ndarray:
        flips = rng.random(genomes.shape, dtype=np.float32) < rate
        return genomes ^ flips.astype(genomes.dtype)


class EntryMutation:
    """Per-entry mutation: each table entry is redrawn at random with probability ``rate``."""

    def __call__(self, genomes: np.ndarray, rate: float, rng: np.random.Generator,
                 layout: TableLayout) -> np.ndarray:
        count = genomes.shape[0]
        shaped = genomes.reshape(count, layout.entries, layout.entry_bits)
        redraw = rng.random((count, layout.entries)) < rate
        fresh = rng.integers(0, 2, size=shaped.shape, dtype=genomes.dtype)
        return np.where(redraw[:, :, None], fresh, shaped).reshape(genomes.shape)
