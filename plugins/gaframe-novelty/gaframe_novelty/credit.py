"""Credit-aware crossover: each entry of a child comes from the parent that does better from that entry.

A table's fitness is one number for the whole table, but an episode reads only some of its entries, and
where the game's dynamics are known each entry's own worth is known too: the expected return from that
state on, under the table (the Gymnasium bridge's exact path; ``Outcome.credit``). Two parents may each
get one part of a task right, say one the way to the passenger and the other the way to the destination.
The one-point crossover mixes them blindly, so the child keeps both parts only by luck; this engine's
crossover takes, entry by entry, the action of the parent whose credit there is higher (a fair coin where
they are equal or either is not known). It is *policy switching* (Chang, Givan and Chong 2004, "parallel
rollout"): the switched policy does at least as well from every state as each of its parents, so what one
table has learnt about a state is never lost to a cut point. Where a game gives no credit the kernel's is
the fitness of the episodes that read the entry, and the crossover takes from the parent whose episodes
through that entry scored higher.

One generation, on (N, L) arrays: the ``elitism`` fittest tables pass unchanged; the run's selection picks
two parents for each other child (by fitness); with probability ``crossover_rate`` a child is the switched
table, else a copy of its first parent; the run's mutation mutates every child. The state is the GA's:
population, generation and generator (the credit is used up by the ``tell`` it precedes).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from gaframe import EngineSetup, GaframeError, Outcome
from gaframe_ga.engine import PopulationEngine
from gaframe_novelty.engine import check_sizes


def switched(first: np.ndarray, second: np.ndarray, first_credit: np.ndarray, second_credit: np.ndarray,
             width: int, rng: np.random.Generator) -> np.ndarray:
    """Children (C, entries x width bits) of parents ``first`` and ``second`` (each (C, entries x width)):
    at each entry the bits of the parent with the higher credit, a fair coin where the credits are equal or
    either is NaN. A coin is drawn for every entry, so the random stream does not depend on the credits."""
    coin = rng.random(first_credit.shape) < 0.5
    take_second = np.where(first_credit < second_credit, True, np.where(first_credit > second_credit, False, coin))
    return np.where(np.repeat(take_second, width, axis=1), second, first)


class TakesCredit:
    """What the engines that want credit share: ``observe`` keeps the credit of the tables ``ask()`` returned,
    checked, and ``_credit_told`` hands it to the ``tell`` it precedes, once."""

    wants = ("credit",)
    label: str
    size: int
    layout: Any
    credit: np.ndarray | None = None

    def observe(self, outcome: Outcome) -> None:
        """The credit of the tables ``ask()`` returned, before their fitness is told."""
        credit = outcome.credit
        shape = (self.size, self.layout.entries)
        if credit is None or np.asarray(credit).shape != shape:
            raise GaframeError(f"{self.label}observe() needs a credit row per table, one value per entry "
                               f"{shape}, got {None if credit is None else np.asarray(credit).shape}")
        self.credit = np.asarray(credit, dtype=np.float64)

    def _credit_told(self) -> np.ndarray:
        """The credit ``observe`` kept, for the ``tell`` it precedes (used up)."""
        if self.credit is None:
            raise GaframeError(f"{self.label}tell() before observe(): the kernel gives the credit first")
        credit, self.credit = self.credit, None
        return credit


class CreditGA(TakesCredit, PopulationEngine):
    """Built from one ``gaframe.EngineSetup``; no options of its own (the run's selection, mutation, rates and
    elitism). See the module."""

    label = "credit engine: "
    fresh_arrays = True  # ask() and state() hand out arrays never changed afterwards

    def __init__(self, setup: EngineSetup) -> None:
        check_sizes(setup, self.label)
        self.elitism = setup.elitism
        self._operators(setup)
        self._start(setup)

    def tell(self, fitness: np.ndarray) -> None:
        """Keep the fittest, breed the rest by policy switching between two selected parents, mutate."""
        fitness = self._fitness(fitness)
        credit = self._credit_told()
        e, rng = self.elitism, self.rng
        children = self.size - e
        parents = np.asarray(self.selection(fitness, 2 * children, rng))
        first, second = parents[:children], parents[children:]
        bred = switched(self.population[first], self.population[second], credit[first], credit[second],
                        self.layout.entry_bits, rng)
        copied = rng.random(children) >= self.crossover_rate
        bred[copied] = self.population[first[copied]]
        nxt = np.empty_like(self.population)
        nxt[:e] = self.population[np.argsort(-fitness, kind="stable")[:e]]
        nxt[e:] = np.asarray(self.mutation(bred, self.mutation_rate, rng, self.layout), dtype=np.uint8)
        self.population = nxt
        self.generation += 1
