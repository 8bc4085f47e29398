"""Deterministic crowding (Mahfoud 1992): a diversity-keeping replacement for the GA.

One generation, all on (N, L) arrays:

1. the parents are paired at random (a permutation: no selection by fitness; with an odd N
   the last parent has no mate and its child is a mutant of it alone);
2. each pair is crossed over with probability ``crossover_rate`` (the run's crossover),
   and every child is mutated at ``mutation_rate`` (the run's mutation);
3. each child is matched to the nearer of its two parents (Hamming distance: the pairing
   with the smaller sum), and the children are evaluated;
4. a child replaces the parent it is matched to when it is at least as fit (``ties``
   ``"child"``, the default: the population drifts across plateaus of equal fitness, as
   the (1+1) EA's parent does), or only when fitter (``ties="parent"``).

Selection and elitism are not used: a parent leaves only for a child at least as fit,
so the best fitness of the parents never falls. Each generation evaluates the N
children, the GA's budget. The kernel's elitist is the best table evaluated.

``ask()`` returns the children to evaluate (in generation 0 the initial population, which
become the first parents). The state is plain data: the children (``population``), the
parents and their fitness, the generation count and the generator's state.
"""

from __future__ import annotations

import numpy as np

from gaframe import EngineSetup, GaframeError
from gaframe_ga.engine import PopulationEngine


class DeterministicCrowding(PopulationEngine):
    """Built from one ``gaframe.EngineSetup``; option ``ties``: ``"child"`` (default) or ``"parent"``."""

    kept = ("parents", "parent_fitness")  # row i of population competes with row i of parents
    label = "crowding engine: "
    fresh_arrays = True  # ask() and state() hand out arrays never changed afterwards (the kernel need not copy)

    def __init__(self, setup: EngineSetup, ties: str = "child") -> None:
        if ties not in ("child", "parent"):
            raise GaframeError(f"crowding engine: ties must be 'child' or 'parent', got {ties!r}")
        if setup.population < 2:
            raise GaframeError(f"crowding engine: population must be >= 2, got {setup.population}")
        self.ties = ties
        self.crossover, self.mutation = setup.crossover, setup.mutation
        self.crossover_rate, self.mutation_rate = setup.crossover_rate, setup.mutation_rate
        self.parents: np.ndarray | None
        self.parent_fitness: np.ndarray | None
        self._start(setup)

    def tell(self, fitness: np.ndarray) -> None:
        """Replace each parent by its child when the child is as fit (or fitter), then breed."""
        fitness = self._fitness(fitness)
        if self.parents is None or self.parent_fitness is None:
            parents, parent_fitness = self.population.copy(), fitness.copy()
        else:
            wins = fitness >= self.parent_fitness if self.ties == "child" else fitness > self.parent_fitness
            parents = np.where(wins[:, None], self.population, self.parents)
            parent_fitness = np.where(wins, fitness, self.parent_fitness)
        self.parents, self.parent_fitness = parents, parent_fitness
        self.population = self._children(parents)
        self.generation += 1

    def _children(self, parents: np.ndarray) -> np.ndarray:
        """Children in the parents' order: child i is matched to parent i."""
        rng, n = self.rng, self.size
        order = rng.permutation(n)
        pairs = n // 2
        left, right = order[:pairs], order[pairs:2 * pairs]
        a, b = parents[left], parents[right]
        cross = rng.random(pairs) < self.crossover_rate
        swap = np.asarray(self.crossover(a, b, rng), dtype=bool)
        swap[~cross] = False
        children = np.empty_like(parents)
        children[left] = np.where(swap, b, a)
        children[right] = np.where(swap, a, b)
        if n % 2:
            children[order[-1]] = parents[order[-1]]
        children = np.asarray(self.mutation(children, self.mutation_rate, rng, self.layout), dtype=np.uint8)
        # each child to the nearer parent: swap the two children of a pair where the crossed match is nearer
        c1, c2 = children[left], children[right]
        straight = (np.count_nonzero(c1 != a, axis=1) + np.count_nonzero(c2 != b, axis=1)
                    <= np.count_nonzero(c1 != b, axis=1) + np.count_nonzero(c2 != a, axis=1))
        children[left] = np.where(straight[:, None], c1, c2)
        children[right] = np.where(straight[:, None], c2, c1)
        return children
