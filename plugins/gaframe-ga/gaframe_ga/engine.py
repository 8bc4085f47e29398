"""The generational GA: ask for the population, tell its fitness, get the next one.

One generation, all on (N, L) arrays:

1. the ``elitism`` best genomes pass unchanged (ties: the lower index first);
2. selection picks 2 * ceil((N - elitism) / 2) parents;
3. each pair is crossed over with probability ``crossover_rate``, else copied
   (the crossover's swap mask is drawn for every pair, so the random stream
   does not depend on which pairs cross);
4. every child is mutated at ``mutation_rate``.

The state (population, generation, the generator's state) is plain data:
``state()`` and ``restore()`` round-trip it without pickle.
"""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from gaframe import EngineSetup, GaframeError


class PopulationEngine:
    """The state every engine of this distribution keeps, as plain data: its population (uint8,
    ``size`` x genome length), the generation count and the generator's state."""

    size: int
    layout: Any
    population: np.ndarray
    generation: int
    rng: np.random.Generator

    def state(self) -> dict[str, Any]:
        return {
            "population": self.population,
            "generation": self.generation,
            "rng": self.rng.bit_generator.state,
        }

    def restore(self, state: Mapping[str, Any]) -> None:
        population = np.asarray(state["population"], dtype=np.uint8)
        if population.shape != (self.size, self.layout.genome_length):
            raise GaframeError(f"checkpoint population has shape {population.shape}, expected "
                               f"({self.size}, {self.layout.genome_length})")
        self.population = population.copy()
        self.generation = int(state["generation"])
        self.rng.bit_generator.state = state["rng"]


class GenerationalGA(PopulationEngine):
    """Built from one ``gaframe.EngineSetup``; it has no options of its own."""

    def __init__(self, setup: EngineSetup) -> None:
        population, layout, elitism = setup.population, setup.layout, setup.elitism
        if population < 2:
            raise GaframeError(f"population must be >= 2, got {population}")
        if not 0 <= elitism < population:
            raise GaframeError(f"elitism must be in [0, {population}), got {elitism}")
        self.layout = layout
        self.size = population
        self.selection = setup.selection
        self.crossover = setup.crossover
        self.mutation = setup.mutation
        self.crossover_rate = setup.crossover_rate
        self.mutation_rate = setup.mutation_rate
        self.elitism = elitism
        self.rng = setup.rng
        if setup.initial is not None:
            initial = np.asarray(setup.initial, dtype=np.uint8)
            if initial.shape != (population, layout.genome_length):
                raise GaframeError(
                    f"initial population must have shape ({population}, {layout.genome_length}), "
                    f"got {initial.shape}"
                )
            self.population = initial.copy()
        else:
            self.population = layout.random(population, self.rng)
        self.generation = 0

    def ask(self) -> np.ndarray:
        """The population to evaluate: an (N, L) uint8 array of 0/1 bits."""
        return self.population

    def tell(self, fitness: np.ndarray) -> None:
        """Record the population's fitness and breed the next generation."""
        fitness = np.asarray(fitness, dtype=np.float64)
        if fitness.shape != (self.size,):
            raise GaframeError(f"tell() needs {self.size} fitness values, got shape {fitness.shape}")
        pop, rng = self.population, self.rng
        e = self.elitism
        n_children = self.size - e
        pairs = (n_children + 1) // 2
        parents = np.asarray(self.selection(fitness, 2 * pairs, rng))
        a, b = pop[parents[:pairs]], pop[parents[pairs:]]
        cross = rng.random(pairs) < self.crossover_rate
        swap = np.asarray(self.crossover(a, b, rng), dtype=bool)
        diff = np.bitwise_xor(a, b)  # where the parents differ ...
        np.bitwise_and(diff, swap.view(np.uint8), out=diff)  # ... and the mask swaps ...
        diff[~cross] = 0  # ... in the pairs that cross (in place: one array, not four)
        nxt = np.empty_like(pop)
        nxt[:e] = pop[np.argsort(-fitness, kind="stable")[:e]]
        np.bitwise_xor(a, diff, out=nxt[e:e + pairs])
        np.bitwise_xor(b[: n_children - pairs], diff[: n_children - pairs], out=nxt[e + pairs:])
        nxt[e:] = self.mutation(nxt[e:], self.mutation_rate, rng, self.layout)
        self.population = nxt
        self.generation += 1

