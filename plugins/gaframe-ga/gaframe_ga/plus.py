"""Plus selection, (mu + lambda) with mu = lambda = N: the GA's breeding, the best N of members and children stay.

One generation, all on (N, L) arrays:

1. selection (the run's, e.g. tournament of 3) picks 2 * ceil(N / 2) parents from the
   members; each pair is crossed over with probability ``crossover_rate`` and every child
   is mutated at ``mutation_rate``: the generational GA's breeding, N children (with
   ``mates`` k > 1, each first parent's mate is the farthest of k selected candidates:
   ``PopulationEngine._bred``);
2. the children are evaluated;
3. the N fittest of the N members and the N children become the members. Ties go to the
   newer table (``ties="child"``, the default): a child as fit as a member takes its place,
   and of two members as fit the one that came in later stays; so on a plateau of equal
   fitness the members are the newest tables on it, and a lineage's neutral steps add up,
   as the (1+1) EA's parent's do. ``ties="parent"`` keeps the older table (a child must be
   fitter to displace a member): the control that says whether that drift is what helps.

The members are kept in the order they stand in (fitness down, ties newer first with
``ties="child"``, older first with ``"parent"``), so the order is their age among equals
and a stable sort of children and members, the preferred ones first, is the whole
replacement; nothing else needs to be kept.

Elitism is not used: a member leaves only for a table at least as fit, so the members'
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


class PlusSelection(PopulationEngine):
    """Built from one ``gaframe.EngineSetup``; options ``ties``: ``"child"`` (default) or ``"parent"``, and
    ``mates`` (default 1: the GA's mating; k > 1 mates each parent with the farthest of k selected candidates)."""

    kept = ("members", "member_fitness")  # in rank order: fitness down, ties by age (see the module)
    label = "plus-selection engine: "
    fresh_arrays = True  # ask() and state() hand out arrays never changed afterwards (the kernel need not copy)

    def __init__(self, setup: EngineSetup, ties: str = "child", mates: int = 1) -> None:
        if setup.population < 2:
            raise GaframeError(f"plus-selection engine: population must be >= 2, got {setup.population}")
        if ties not in ("child", "parent"):
            raise GaframeError(f"plus-selection engine: ties must be 'child' or 'parent', got {ties!r}")
        self.ties = ties
        self._operators(setup)
        self.mates = self._mates(mates, setup.population)
        self.members: np.ndarray | None
        self.member_fitness: np.ndarray | None
        self._start(setup)

    def tell(self, fitness: np.ndarray) -> None:
        """The N fittest of members and children stay (ties: the newer with ``ties="child"``); then breed."""
        fitness = self._fitness(fitness)
        if self.members is None or self.member_fitness is None:
            tables, values = self.population, fitness
        elif self.ties == "child":
            tables = np.concatenate([self.population, self.members])
            values = np.concatenate([fitness, self.member_fitness])
        else:
            tables = np.concatenate([self.members, self.population])
            values = np.concatenate([self.member_fitness, fitness])
        keep = np.argsort(-values, kind="stable")[:self.size]
        self.members, self.member_fitness = tables[keep], values[keep]
        self.population = self._bred(self.members, self.member_fitness, self.mates)
        self.generation += 1
