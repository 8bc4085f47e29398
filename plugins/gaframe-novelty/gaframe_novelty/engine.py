"""Novelty with fitness: the GA's breeding, parents picked by fitness plus how new their behaviour is.

Where the reward is sparse every table scores the same until one reaches the goal, and a GA that sees
only the fitness drifts. This engine asks the kernel for each table's behaviour descriptor
(``wants = ("behaviour",)``; the game's ``behaviour(episodes)``, by default the entries each episode
read) and ranks tables by

    score = fitness + weight * novelty

where ``novelty`` is the mean, over its ``neighbours`` nearest tables (the rest of the population and
an archive of past behaviours), of the mean squared difference per descriptor dimension: for the
default 0/1 descriptor, the share of entries one table reads and the other does not. It is Lehman and
Stanley's novelty search, added to the fitness as a weighted sum (Cuccu and Gomez's "when novelty is
not enough" blend): on a plateau the new behaviour breeds, once some table scores the fitness decides.

One generation, on (N, L) arrays: the ``elitism`` fittest tables (by fitness, not score) pass
unchanged; the run's selection picks parents by score; the GA's crossover and mutation breed the rest
(``PopulationEngine._bred``); ``add`` randomly chosen members' behaviours enter the archive, which keeps
the last ``archive`` of them. The state is plain data: the population, the generator, the archive.
"""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from gaframe import EngineSetup, GaframeError, Outcome
from gaframe_ga.engine import PopulationEngine


def check_sizes(setup: EngineSetup, label: str) -> None:
    """The population and elitism an engine of this distribution breeds with: at least 2 tables, elitism in
    [0, population); ``label`` names the engine in the error ("novelty engine: ")."""
    if setup.population < 2:
        raise GaframeError(f"{label}population must be >= 2, got {setup.population}")
    if not 0 <= setup.elitism < setup.population:
        raise GaframeError(f"{label}elitism must be in [0, {setup.population}), got {setup.elitism}")


def novelty(behaviour: np.ndarray, archive: np.ndarray, neighbours: int) -> np.ndarray:
    """Each row's mean squared distance per dimension to its ``neighbours`` nearest among the other rows and
    the archive's (all of them where there are fewer)."""
    count, dims = behaviour.shape
    reference = np.concatenate([behaviour, archive]) if len(archive) else behaviour
    own = np.einsum("ij,ij->i", behaviour, behaviour)
    theirs = own if reference is behaviour else np.einsum("ij,ij->i", reference, reference)
    distance = own[:, None] + theirs[None, :] - 2.0 * (behaviour @ reference.T)
    np.maximum(distance, 0.0, out=distance)
    distance[np.arange(count), np.arange(count)] = np.inf  # not its own neighbour
    k = min(neighbours, reference.shape[0] - 1)
    if k < 1:
        return np.zeros(count)
    nearest = np.partition(distance, k - 1, axis=1)[:, :k]
    return nearest.mean(axis=1) / dims


class NoveltyGA(PopulationEngine):
    """Built from one ``gaframe.EngineSetup``; options ``weight`` (1.0), ``neighbours`` (15), ``archive`` (500),
    ``add`` (2) and ``mates`` (1; k > 1 mates each parent with the farthest of k). See the module."""

    wants = ("behaviour",)
    label = "novelty engine: "
    fresh_arrays = True  # ask() and state() hand out arrays never changed afterwards

    def __init__(self, setup: EngineSetup, weight: float = 1.0, neighbours: int = 15, archive: int = 500,
                 add: int = 2, mates: int = 1) -> None:
        check_sizes(setup, self.label)
        if isinstance(weight, bool) or not isinstance(weight, (int, float)) or not weight >= 0:
            raise GaframeError(f"novelty engine: weight must be a number >= 0 (0: the fitness alone), got {weight!r}")
        for name, value, low in (("neighbours", neighbours, 1), ("archive", archive, 0), ("add", add, 0)):
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                raise GaframeError(f"novelty engine: {name} must be an integer >= {low}, got {value!r}")
        self.weight, self.neighbours, self.capacity, self.add = float(weight), neighbours, archive, add
        self.elitism = setup.elitism
        self._operators(setup)
        self.mates = self._mates(mates, setup.population)
        self.archive = np.zeros((0, 0), dtype=np.float32)
        self.archived = 0  # behaviours added so far: the next one overwrites slot archived % capacity
        self.behaviour: np.ndarray | None = None
        self.novelty: np.ndarray | None = None  # the last generation's, for a reader (the tests, a plot)
        self._start(setup)

    def observe(self, outcome: Outcome) -> None:
        """The behaviour of the population ``ask()`` returned, before its fitness is told."""
        behaviour = outcome.behaviour
        if behaviour is None or np.asarray(behaviour).shape[0] != self.size:
            raise GaframeError(f"novelty engine: observe() needs a behaviour row per table ({self.size}), got "
                               f"{None if behaviour is None else np.asarray(behaviour).shape}")
        self.behaviour = np.asarray(behaviour, dtype=np.float64)

    def tell(self, fitness: np.ndarray) -> None:
        """Rank by fitness + weight * novelty, keep the fittest, breed the rest, grow the archive."""
        fitness = self._fitness(fitness)
        if self.behaviour is None:
            raise GaframeError("novelty engine: tell() before observe(): the kernel gives the behaviour first")
        behaviour, self.behaviour = self.behaviour, None
        if self.archive.shape[1] != behaviour.shape[1]:
            if len(self.archive):
                raise GaframeError(f"novelty engine: behaviour has {behaviour.shape[1]} columns, the archive "
                                   f"{self.archive.shape[1]}")
            self.archive = np.zeros((0, behaviour.shape[1]), dtype=np.float32)
        self.novelty = novelty(behaviour, self.archive.astype(np.float64), self.neighbours)
        score = fitness + self.weight * self.novelty
        e = self.elitism
        nxt = np.empty_like(self.population)
        nxt[:e] = self.population[np.argsort(-fitness, kind="stable")[:e]]
        nxt[e:] = self._bred(self.population, score, self.mates)[:self.size - e]
        self._archive(behaviour)
        self.population = nxt
        self.generation += 1

    def curves(self) -> dict[str, float]:
        """The population's mean novelty this generation: history.csv's ``engine.novelty``, which ``gaframe plot``
        draws beside the fitness."""
        return {} if self.novelty is None else {"novelty": float(self.novelty.mean())}

    def _archive(self, behaviour: np.ndarray) -> None:
        if not self.capacity or not self.add:
            return
        chosen = self.rng.choice(self.size, size=min(self.add, self.size), replace=False)
        rows = behaviour[chosen].astype(np.float32)
        if len(self.archive) < self.capacity:
            room = self.capacity - len(self.archive)
            self.archive = np.concatenate([self.archive, rows[:room]])
            rows = rows[room:]
            self.archived += min(room, len(chosen))
        for row in rows:  # full: the oldest goes
            self.archive[self.archived % self.capacity] = row
            self.archived += 1

    def state(self) -> dict[str, Any]:
        state = super().state()
        state["archive"] = self.archive.copy()
        state["archived"] = self.archived
        return state

    def restore(self, state: Mapping[str, Any]) -> None:
        super().restore(state)
        archive = np.asarray(state.get("archive", np.zeros((0, 0))), dtype=np.float32)
        if archive.ndim != 2 or len(archive) > self.capacity:
            raise GaframeError(f"novelty engine: checkpoint archive has shape {archive.shape}, expected at most "
                               f"{self.capacity} rows")
        self.archive = archive.copy()
        self.archived = int(state.get("archived", len(archive)))
        self.behaviour = None
