"""Restricted tournament replacement (Harik 1995): the GA's breeding, a niching replacement.

One generation, all on (N, L) arrays but the replacement:

1. selection (the run's, e.g. tournament of 3) picks 2 * ceil(N / 2) parents from the
   members; each pair is crossed over with probability ``crossover_rate`` and every child
   is mutated at ``mutation_rate``: the generational GA's breeding, N children (with
   ``mates`` k > 1, each first parent's mate is the farthest of k selected candidates:
   ``PopulationEngine._bred``);
2. the children are evaluated;
3. one child after the other: ``window`` members are drawn at random (without
   replacement), and the child replaces the one nearest to it (Hamming distance; ties: the
   first drawn) when it is at least as fit (``ties="child"``, the default: the members drift
   across plateaus of equal fitness, as the (1+1) EA's parent does) or only when fitter
   (``ties="parent"``).

Elitism is not used: a member leaves only for a child at least as fit, so the members'
best fitness never falls. Each generation evaluates the N children, the GA's budget; the
kernel's elitist is the best table evaluated.

``ask()`` returns the children to evaluate (in generation 0 the initial population, which
become the first members). The state is plain data: the children (``population``), the
members and their fitness, the generation count and the generator's state.
"""

from __future__ import annotations

import numpy as np

from gaframe import EngineSetup, GaframeError
from gaframe_ga.engine import PopulationEngine


class RestrictedTournament(PopulationEngine):
    """Built from one ``gaframe.EngineSetup``; options ``window`` (default 10), ``ties`` and ``mates`` (default 1:
    the GA's mating; k > 1 mates each parent with the farthest of k selected candidates)."""

    kept = ("members", "member_fitness")
    label = "restricted-tournament engine: "
    fresh_arrays = True  # ask() and state() hand out arrays never changed afterwards (the kernel need not copy)

    def __init__(self, setup: EngineSetup, window: int = 10, ties: str = "child", mates: int = 1) -> None:
        name = "restricted-tournament engine"
        if setup.population < 2:
            raise GaframeError(f"{name}: population must be >= 2, got {setup.population}")
        if isinstance(window, bool) or not isinstance(window, int) or not 1 <= window <= setup.population:
            raise GaframeError(f"{name}: window must be an integer in [1, {setup.population}] (the population), "
                               f"got {window!r}")
        if ties not in ("child", "parent"):
            raise GaframeError(f"{name}: ties must be 'child' or 'parent', got {ties!r}")
        self.window, self.ties = window, ties
        self._operators(setup)
        self.mates = self._mates(mates, setup.population)
        self.members: np.ndarray | None
        self.member_fitness: np.ndarray | None
        self._start(setup)

    def tell(self, fitness: np.ndarray) -> None:
        """Each child replaces the nearest of ``window`` random members when as fit; then breed."""
        fitness = self._fitness(fitness)
        if self.members is None or self.member_fitness is None:
            members, member_fitness = self.population.copy(), fitness.copy()
        else:
            members, member_fitness = self.members.copy(), self.member_fitness.copy()
            windows = np.argsort(self.rng.random((self.size, self.size)), axis=1)[:, :self.window]
            for child, (genome, value) in enumerate(zip(self.population, fitness)):
                window = windows[child]
                nearest = window[np.argmin(np.count_nonzero(members[window] != genome, axis=1))]
                if value > member_fitness[nearest] or (value == member_fitness[nearest] and self.ties == "child"):
                    members[nearest] = genome
                    member_fitness[nearest] = value
        self.members, self.member_fitness = members, member_fitness
        self.population = self._bred(members, member_fitness, self.mates)
        self.generation += 1
