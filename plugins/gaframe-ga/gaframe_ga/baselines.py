"""Two engines to measure the GA against, with the same evaluation budget.

``random-sampling``: every generation is a fresh population of random tables; nothing is
learned from fitness. ``population x generations`` tables are played, as the GA plays
(the kernel counts only new tables of a deterministic game, so a repeat costs nothing).

``one-plus-one``: the (1+1) EA. Its population is two: the parent and one mutant of it
(the run's mutation operator at the run's rate); the mutant replaces the parent when it
is at least as fit, so the parent drifts across plateaus of equal fitness. Run it with
``--population 2`` and ``generations`` = the budget: on a deterministic game the parent's
fitness is cached, so each generation costs one evaluation (``result.json`` counts them).
Selection and crossover are not used.
"""

from __future__ import annotations

import numpy as np

from gaframe import EngineSetup, GaframeError
from gaframe_ga.engine import PopulationEngine


class _Engine(PopulationEngine):
    fresh_arrays = True  # ask() and state() hand out arrays never changed afterwards (the kernel need not copy)

    def __init__(self, setup: EngineSetup) -> None:
        self.mutation, self.mutation_rate = setup.mutation, setup.mutation_rate
        self._start(setup)


class RandomSearch(_Engine):
    """A fresh random population every generation."""

    def tell(self, fitness: np.ndarray) -> None:
        self._fitness(fitness)
        self.population = self.layout.random(self.size, self.rng)
        self.generation += 1


class OnePlusOne(_Engine):
    """The (1+1) EA: row 0 is the parent, row 1 its mutant; the mutant wins ties."""

    def __init__(self, setup: EngineSetup) -> None:
        if setup.population != 2:
            raise GaframeError(f"one-plus-one: the (1+1) EA plays a parent and one mutant: run it with "
                               f"--population 2 (got {setup.population}); its budget is --generations")
        super().__init__(setup)
        # with a seeded start (--from, a round), the parent is the elitist in row 0
        self.population[1] = self._mutant(self.population[0])

    def _mutant(self, parent: np.ndarray) -> np.ndarray:
        return self.mutation(parent[None, :].copy(), self.mutation_rate, self.rng, self.layout)[0]

    def tell(self, fitness: np.ndarray) -> None:
        fitness = self._fitness(fitness)
        parent = self.population[1] if fitness[1] >= fitness[0] else self.population[0]
        self.population = np.stack([parent, self._mutant(parent)])
        self.generation += 1
