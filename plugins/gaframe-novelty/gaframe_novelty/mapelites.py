"""MAP-Elites (Mouret and Clune 2015): the best table for each kind of behaviour, on a grid.

The behaviour descriptor (``wants = ("behaviour",)``: the game's ``behaviour(episodes)``, values in
[0, 1]) is cut into ``bins`` equal cells per dimension; the archive keeps, for each cell, the fittest
table whose behaviour fell in it. Each generation after the first, the N tables asked about are
children of elites drawn uniformly from the filled cells (two per child: the run's crossover with
probability ``crossover_rate``, then the run's mutation); each child takes its cell's place if it is
fitter than the cell's elite (or the cell is empty; of several children in one cell, the fittest).

The archive is a map of different solutions: the maze's (final row, final column, share collected), the
vehicle's (x, y, laps, crashed). ``gaframe plot RUN`` draws it (``archive.png``: the first two
dimensions, each cell coloured by the best fitness over the others) from the checkpoint, where it is
kept as plain arrays and from which a resumed run continues exactly.

A descriptor of more than ``MAX_DIMENSIONS`` numbers (the kernel's default, the entries a table read)
does not fit a grid: such a run stops with one line that says to use the novelty engine.
"""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from gaframe import EngineSetup, GaframeError, Outcome
from gaframe_ga.engine import PopulationEngine

#: Behaviour dimensions a grid archive takes (bins ** dims cells).
MAX_DIMENSIONS = 4
MAX_CELLS = 1_000_000


class MapElites(PopulationEngine):
    """Built from one ``gaframe.EngineSetup``; option ``bins`` (10 per dimension). See the module."""

    wants = ("behaviour",)
    label = "map-elites engine: "
    fresh_arrays = True  # ask() and state() hand out arrays never changed afterwards

    def __init__(self, setup: EngineSetup, bins: int = 10) -> None:
        if isinstance(bins, bool) or not isinstance(bins, int) or not 2 <= bins <= 1000:
            raise GaframeError(f"map-elites engine: bins must be an integer in [2, 1000], got {bins!r}")
        if setup.population < 1:
            raise GaframeError(f"map-elites engine: population must be >= 1, got {setup.population}")
        self.bins = bins
        self._operators(setup)  # the run's crossover and mutation at their rates (its selection is not used)
        self._start(setup)  # layout, size, generator, the first population (setup.initial, checked, or random)
        self.dims = 0  # fixed by the first behaviour seen
        self.cells = np.zeros(0, dtype=np.int64)                      # the filled cells' indices, ascending
        self.elites = np.zeros((0, self.layout.genome_length), np.uint8)
        self.elite_fitness = np.zeros(0)
        self.elite_behaviour = np.zeros((0, 0))
        self.behaviour: np.ndarray | None = None
        self.names: list[str] = []  # the game's names of the behaviour's columns, for the picture

    def observe(self, outcome: Outcome) -> None:
        behaviour = outcome.behaviour
        if behaviour is None or np.asarray(behaviour).shape[0] != self.size:
            raise GaframeError(f"map-elites engine: observe() needs a behaviour row per table ({self.size})")
        behaviour = np.asarray(behaviour, dtype=np.float64)
        dims = behaviour.shape[1]
        if dims > MAX_DIMENSIONS or self.bins ** dims > MAX_CELLS:
            raise GaframeError(f"map-elites engine: the behaviour has {dims} numbers a table, more than a grid "
                               f"archive takes ({MAX_DIMENSIONS} at most, {MAX_CELLS:,} cells); the game gives no "
                               f"short descriptor (without behaviour(episodes) it is the entries each table read): "
                               f"use --engine novelty")
        self.behaviour = behaviour
        self.names = [str(n) for n in outcome.behaviour_names]

    def cell_of(self, behaviour: np.ndarray) -> np.ndarray:
        """The grid cell of each behaviour row: each value's bin in [0, 1] (clipped), row-major."""
        index = np.clip((behaviour * self.bins).astype(np.int64), 0, self.bins - 1)
        return np.ravel_multi_index(tuple(index.T), (self.bins,) * behaviour.shape[1])

    def tell(self, fitness: np.ndarray) -> None:
        fitness = self._fitness(fitness)
        if self.behaviour is None:
            raise GaframeError("map-elites engine: tell() before observe(): the kernel gives the behaviour first")
        behaviour, self.behaviour = self.behaviour, None
        if not self.dims:
            self.dims = behaviour.shape[1]
            self.elite_behaviour = np.zeros((0, self.dims))
        elif behaviour.shape[1] != self.dims:
            raise GaframeError(f"map-elites engine: behaviour has {behaviour.shape[1]} numbers, the archive "
                               f"{self.dims}")
        self._insert(self.population, fitness, behaviour)
        self.population = self._children()
        self.generation += 1

    def curves(self) -> dict[str, float]:
        """The archive's coverage (the share of its bins ** dims cells that hold an elite) and its filled cells:
        history.csv's ``engine.coverage`` and ``engine.cells``, which ``gaframe plot`` draws beside the fitness."""
        if not self.dims:
            return {}
        return {"coverage": len(self.cells) / float(self.bins) ** self.dims, "cells": float(len(self.cells))}

    def _insert(self, tables: np.ndarray, fitness: np.ndarray, behaviour: np.ndarray) -> None:
        """Each cell keeps the fittest of its elite and the children that fell in it (ties: the elite)."""
        cells = self.cell_of(behaviour)
        order = np.lexsort((-fitness, cells))  # by cell, the fittest first
        first = np.ones(len(order), dtype=bool)
        first[1:] = cells[order][1:] != cells[order][:-1]
        best = order[first]  # the fittest child of each cell it reached
        where = np.searchsorted(self.cells, cells[best])
        known = (where < len(self.cells)) & (self.cells[np.minimum(where, len(self.cells) - 1)] == cells[best]) \
            if len(self.cells) else np.zeros(len(best), dtype=bool)
        better = known.copy()
        better[known] = fitness[best[known]] > self.elite_fitness[where[known]]
        elites, elite_fitness, elite_behaviour = self.elites.copy(), self.elite_fitness.copy(), \
            self.elite_behaviour.copy()
        replace = best[better]
        elites[where[better]] = tables[replace]
        elite_fitness[where[better]] = fitness[replace]
        elite_behaviour[where[better]] = behaviour[replace]
        new = best[~known]
        cells_all = np.concatenate([self.cells, cells[new]])
        keep = np.argsort(cells_all, kind="stable")
        self.cells = cells_all[keep]
        self.elites = np.concatenate([elites, tables[new]])[keep]
        self.elite_fitness = np.concatenate([elite_fitness, fitness[new]])[keep]
        self.elite_behaviour = np.concatenate([elite_behaviour, behaviour[new]])[keep]

    def _children(self) -> np.ndarray:
        filled = len(self.cells)
        a = self.elites[self.rng.integers(0, filled, self.size)]
        b = self.elites[self.rng.integers(0, filled, self.size)]
        cross = self.rng.random(self.size) < self.crossover_rate
        swap = np.asarray(self.crossover(a, b, self.rng), dtype=bool)
        swap[~cross] = False
        children = np.where(swap, b, a)
        return np.asarray(self.mutation(children, self.mutation_rate, self.rng, self.layout), dtype=np.uint8)

    def state(self) -> dict[str, Any]:
        return {**super().state(), "dims": self.dims, "cells": self.cells, "elites": self.elites,
                "elite_fitness": self.elite_fitness, "elite_behaviour": self.elite_behaviour, "bins": self.bins,
                "names": list(self.names)}

    def restore(self, state: Mapping[str, Any]) -> None:
        if int(state.get("bins", self.bins)) != self.bins:
            raise GaframeError(f"map-elites engine: the checkpoint's archive has {state['bins']} bins a dimension, "
                               f"this run {self.bins}")
        super().restore(state)  # population, generation, generator
        self.dims = int(state["dims"])
        self.cells = np.asarray(state["cells"], dtype=np.int64).copy()
        self.elites = np.asarray(state["elites"], dtype=np.uint8).reshape(len(self.cells), -1).copy()
        self.elite_fitness = np.asarray(state["elite_fitness"], dtype=np.float64).copy()
        self.elite_behaviour = np.asarray(state["elite_behaviour"], dtype=np.float64).reshape(len(self.cells),
                                                                                              self.dims).copy()
        self.behaviour = None
        self.names = [str(n) for n in state.get("names", [])]
