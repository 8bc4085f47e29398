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

from gaframe import Checked, EngineSetup, GaframeError
from gaframe_ga.operators import BitFlip, OnePoint

#: The built-in one-point crossover breeds this many bytes of parents a block at a time: its four scratch
#: arrays stay at 4 x 16 MB whatever the population (the paper's population of 100 is one block).
BLOCK_BYTES = 16 * 2**20

#: A population of this many bytes or more (uint8 bits) is packed, 8 bits to a byte, when its fitness is told,
#: and bred from the packed copy a block at a time, so that it and the next population are not both held as
#: one byte a bit: 100,000 tables of 8192 bits hold 100 MB and 800 MB, not twice 800 MB. The children are
#: the same bytes. (The kernel keeps no other reference to a population it evaluated: its fitness cache
#: keeps rows this large packed, and a checkpoint written lets go of the arrays it wrote.)
PACK_BYTES = 64 * 2**20


class PopulationEngine:
    """The state every engine of this distribution keeps, as plain data: its population (uint8,
    ``size`` x genome length), the generation count and the generator's state; and, for an
    engine that keeps tables besides the ones it asks about (``kept = ("parents",
    "parent_fitness")``), those tables and their fitness (None before the first ``tell``)."""

    size: int
    layout: Any
    population: np.ndarray
    generation: int
    rng: np.random.Generator
    kept: tuple[str, str] | None = None
    label = ""  # how errors name the engine ("crowding engine: ...")

    def _start(self, setup: EngineSetup) -> None:
        """The layout, size, generator and first population (``setup.initial``, checked, or random)."""
        self.layout, self.size, self.rng = setup.layout, setup.population, setup.rng
        if setup.initial is not None:
            initial = np.asarray(setup.initial, dtype=np.uint8)
            if initial.shape != (self.size, self.layout.genome_length):
                raise GaframeError(f"{self.label}initial population must have shape ({self.size}, "
                                   f"{self.layout.genome_length}), got {initial.shape}")
            self.population = initial.copy()
        else:
            self.population = self.layout.random(self.size, self.rng)
        self.generation = 0
        if self.kept is not None:
            for name in self.kept:
                setattr(self, name, None)

    def _operators(self, setup: EngineSetup) -> None:
        """The run's selection, crossover and mutation and their rates, for ``_bred``."""
        self.selection, self.crossover, self.mutation = setup.selection, setup.crossover, setup.mutation
        self.crossover_rate, self.mutation_rate = setup.crossover_rate, setup.mutation_rate

    def _bred(self, members: np.ndarray, fitness: np.ndarray, mates: int = 1) -> np.ndarray:
        """The GA's breeding without elitism, ``size`` children of ``members``: the run's selection picks
        2 * ceil(N / 2) parents by ``fitness``, each pair is crossed over with probability
        ``crossover_rate`` (the swap mask drawn for every pair) and every child is mutated at
        ``mutation_rate``; the children of pair i are rows i and pairs + i (the last dropped for an odd N).

        ``mates`` k > 1 mates tables far apart (negative assortative mating, as CHC's incest prevention
        keeps near tables from mating): the selection picks ceil(N / 2) * (1 + k) parents, the first
        ceil(N / 2) and then k candidates for each one's mate, of which the farthest from it (Hamming
        distance; ties: the first picked) is its mate. ``mates=1`` is the breeding above, draw for draw."""
        rng, n = self.rng, self.size
        pairs = (n + 1) // 2
        if mates == 1:
            parents = np.asarray(self.selection(fitness, 2 * pairs, rng))
            a, b = members[parents[:pairs]], members[parents[pairs:]]
        else:
            parents = np.asarray(self.selection(fitness, pairs * (1 + mates), rng))
            a, candidates = members[parents[:pairs]], members[parents[pairs:].reshape(pairs, mates)]
            farthest = np.argmax(np.count_nonzero(candidates != a[:, None, :], axis=2), axis=1)
            b = candidates[np.arange(pairs), farthest]
        cross = rng.random(pairs) < self.crossover_rate
        swap = np.asarray(self.crossover(a, b, rng), dtype=bool)
        swap[~cross] = False
        children = np.concatenate([np.where(swap, b, a), np.where(swap, a, b)])[:n]
        return np.asarray(self.mutation(children, self.mutation_rate, rng, self.layout), dtype=np.uint8)

    def _mates(self, mates: Any, population: int) -> int:
        """The ``mates`` option checked: an integer in [1, population]."""
        if isinstance(mates, bool) or not isinstance(mates, int) or not 1 <= mates <= population:
            raise GaframeError(f"{self.label}mates must be an integer in [1, {population}] (the population), "
                               f"got {mates!r}")
        return mates

    def ask(self) -> np.ndarray:
        """The tables to evaluate, an (N, L) uint8 array of 0/1 bits: the population (for the niching
        engines the children, in generation 0 the initial population)."""
        return self.population

    def _fitness(self, fitness: np.ndarray) -> np.ndarray:
        fitness = np.asarray(fitness, dtype=np.float64)
        if fitness.shape != (self.size,):
            raise GaframeError(f"tell() needs {self.size} fitness values, got shape {fitness.shape}")
        return fitness

    def state(self) -> dict[str, Any]:
        state = {
            "population": self.population,
            "generation": self.generation,
            "rng": self.rng.bit_generator.state,
        }
        for name in self.kept or ():
            state[name] = getattr(self, name)
        return state

    def restore(self, state: Mapping[str, Any]) -> None:
        population = np.asarray(state["population"], dtype=np.uint8)
        if population.shape != (self.size, self.layout.genome_length):
            raise GaframeError(f"checkpoint population has shape {population.shape}, expected "
                               f"({self.size}, {self.layout.genome_length})")
        self.population = population.copy()
        self.generation = int(state["generation"])
        self.rng.bit_generator.state = state["rng"]
        if self.kept is None:
            return
        tables, values = self.kept
        genomes, fitness = state.get(tables), state.get(values)
        if genomes is None or fitness is None:
            setattr(self, tables, None)
            setattr(self, values, None)
            return
        genomes = np.asarray(genomes, dtype=np.uint8)
        fitness = np.asarray(fitness, dtype=np.float64)
        if genomes.shape != self.population.shape or fitness.shape != (self.size,):
            raise GaframeError(f"{self.label}checkpoint {tables} have shape {genomes.shape} and fitness "
                               f"{fitness.shape}, expected {self.population.shape} and ({self.size},)")
        setattr(self, tables, genomes.copy())
        setattr(self, values, fitness.copy())


class GenerationalGA(PopulationEngine):
    """Built from one ``gaframe.EngineSetup``; it has no options of its own."""

    fresh_arrays = True  # ask() and state() hand out arrays never changed afterwards (the kernel need not copy)

    def __init__(self, setup: EngineSetup) -> None:
        population, layout, elitism = setup.population, setup.layout, setup.elitism
        if population < 2:
            raise GaframeError(f"population must be >= 2, got {population}")
        if not 0 <= elitism < population:
            raise GaframeError(f"elitism must be in [0, {population}), got {elitism}")
        self.selection = setup.selection
        self.crossover = setup.crossover
        self.mutation = setup.mutation
        self.crossover_rate = setup.crossover_rate
        self.mutation_rate = setup.mutation_rate
        self.elitism = elitism
        self._start(setup)

    def tell(self, fitness: np.ndarray) -> None:
        """Record the population's fitness and breed the next generation."""
        fitness = self._fitness(fitness)
        pop, rng = self.population, self.rng
        e = self.elitism
        n_children = self.size - e
        pairs = (n_children + 1) // 2
        length = pop.shape[1]
        parents = np.asarray(self.selection(fitness, 2 * pairs, rng))
        if parents.shape != (2 * pairs,) or parents.min() < 0 or parents.max() >= self.size:
            raise GaframeError(f"selection returned {parents!r}: {2 * pairs} indices in [0, {self.size}) wanted")
        # the parents, their differences and the swap mask go into buffers kept from one generation to
        # the next (only the new population is a new array): fresh arrays of this size each generation
        # cost the process page faults worth as much as the breeding itself
        cross = rng.random(pairs) < self.crossover_rate
        crossover = _builtin(self.crossover)
        one_point = type(crossover) is OnePoint and length >= 2
        elite = pop[np.argsort(-fitness, kind="stable")[:e]]
        if one_point and pop.nbytes >= PACK_BYTES:  # bred from a packed copy; the population let go of now
            source: Any = _Packed(np.packbits(pop, axis=1), length)
            self.population = None  # type: ignore[assignment]
            del pop
        else:
            source = pop
        try:
            self._tell(source, parents, cross, elite, one_point)
        except BaseException:
            if type(source) is _Packed:  # an operator's error: the population as it was
                self.population = np.unpackbits(source.packed, axis=1, count=length)
            raise
        self.generation += 1

    def _tell(self, pop: Any, parents: np.ndarray, cross: np.ndarray, elite: np.ndarray, one_point: bool) -> None:
        """The next population from ``pop`` (uint8 bits, or a :class:`_Packed` copy on the one-point
        path), the selected ``parents``, which pairs ``cross`` and the ``elite``; ``one_point``: the
        built-in one-point crossover, bred a block at a time."""
        rng, e = self.rng, self.elitism
        n_children = self.size - e
        pairs = (n_children + 1) // 2
        length = self.layout.genome_length
        nxt = np.empty((self.size, length), np.uint8)
        nxt[:e] = elite
        if one_point:
            # the built-in's cut points, drawn as OnePoint.mask draws them, then the pairs bred a block at a
            # time: the scratch arrays hold one block (BLOCK_BYTES), not the population (100,000 tables of
            # 8192 bits would need four arrays of 400 MB), and the children are the same bytes
            cut = rng.integers(1, length, size=pairs)
            block = max(1, min(pairs, BLOCK_BYTES // length))
            scratch = self._buffers(block, length)
            for start in range(0, pairs, block):
                stop = min(pairs, start + block)
                a, b, diff, mask, positions = scratch if stop - start == block else (
                    *(x[:stop - start] for x in scratch[:4]), scratch[4])  # the last, shorter block
                np.greater_equal(positions, cut[start:stop, None], out=mask)
                self._breed(pop, parents[start:stop], parents[pairs + start:pairs + stop], mask,
                            cross[start:stop], (a, b, diff))
                np.bitwise_xor(a, diff, out=nxt[e + start:e + stop])
                second = min(stop, n_children - pairs)  # the last pair may give one child only
                if second > start:
                    np.bitwise_xor(b[:second - start], diff[:second - start], out=nxt[e + pairs + start:e + pairs + second])
        else:  # an operator of the user's sees the whole of a and b, as the contract says
            a, b, diff, mask, positions = self._buffers(pairs, length)
            np.take(pop, parents[:pairs], axis=0, out=a, mode="clip")  # in range (checked): no buffered copy
            np.take(pop, parents[pairs:], axis=0, out=b, mode="clip")
            swap = np.asarray(self.crossover(a, b, rng), dtype=bool)
            np.bitwise_xor(a, b, out=diff)  # where the parents differ ...
            np.bitwise_and(diff, swap.view(np.uint8), out=diff)  # ... and the mask swaps ...
            diff[~cross] = 0  # ... in the pairs that cross
            np.bitwise_xor(a, diff, out=nxt[e:e + pairs])
            np.bitwise_xor(b[: n_children - pairs], diff[: n_children - pairs], out=nxt[e + pairs:])
        if type(_builtin(self.mutation)) is BitFlip:  # the built-in mutates the children where they are
            BitFlip.flip(nxt[e:], self.mutation_rate, rng)
        else:
            nxt[e:] = self.mutation(nxt[e:], self.mutation_rate, rng, self.layout)
        self.population = nxt

    @staticmethod
    def _breed(pop: np.ndarray, first: np.ndarray, second: np.ndarray, mask: np.ndarray, cross: np.ndarray,
               scratch: tuple[np.ndarray, np.ndarray, np.ndarray]) -> None:
        """Parents a and b of a block of pairs, and ``diff``: the bits the pairs that cross swap."""
        a, b, diff = scratch
        if type(pop) is _Packed:
            a[:] = np.unpackbits(pop.packed[first], axis=1, count=pop.length)
            b[:] = np.unpackbits(pop.packed[second], axis=1, count=pop.length)
        else:
            np.take(pop, first, axis=0, out=a, mode="clip")  # in range (checked): no buffered copy
            np.take(pop, second, axis=0, out=b, mode="clip")
        np.bitwise_xor(a, b, out=diff)  # where the parents differ ...
        np.bitwise_and(diff, mask.view(np.uint8), out=diff)  # ... and the mask swaps ...
        diff[~cross] = 0  # ... in the pairs that cross

    def _buffers(self, pairs: int, length: int) -> tuple[np.ndarray, ...]:
        """The breeding's scratch arrays: parents a and b, their differences (uint8), the swap mask
        (bool), each (pairs, length), and ``arange(length)``; never handed out."""
        buffers = getattr(self, "_scratch", None)
        if buffers is None or buffers[0].shape != (pairs, length):
            buffers = self._scratch = (np.empty((pairs, length), np.uint8), np.empty((pairs, length), np.uint8),
                                       np.empty((pairs, length), np.uint8), np.empty((pairs, length), bool),
                                       np.arange(length))
        return buffers


class _Packed:
    """A population packed 8 bits to a byte (``packed``), of genomes of ``length`` bits."""

    __slots__ = ("packed", "length")

    def __init__(self, packed: np.ndarray, length: int) -> None:
        self.packed, self.length = packed, length


def _builtin(component: Any) -> Any:
    """The operator inside the kernel's ``Checked`` wrapper (whose checks a built-in operator, whose
    output is right by construction, does not need), else the component itself."""
    return component.component if type(component) is Checked else component
