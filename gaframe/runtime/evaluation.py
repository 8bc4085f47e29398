"""A generation's fitness: the evaluator's values, checked, through the fitness cache.

:class:`Evaluation` is what the generation loop calls once a generation. For a deterministic
game it plays only the genomes the previous generation did not (the elitists and unchanged
children are looked up), and counts the episodes actually played; for any other game it plays
every genome. Every value is checked (:func:`~gaframe.contract.checks.check_fitness`) and an
evaluator's error says which genome of the population, in which generation.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from gaframe.contract.checks import check_fitness
from gaframe.contract.errors import GaframeError, PluginError
from gaframe.runtime.cache import FitnessCache
from gaframe.runtime.seeds import generation_seed


class Evaluation:
    """Genomes -> fitness for one run: ``seed`` its master seed, ``who`` the evaluator's label.

    ``cache`` holds the last generation's fitness by genome (deterministic games only);
    ``evaluations`` counts the episodes played; ``fresh_populations`` says the engine hands out a
    new array each generation and never changes it (:func:`~gaframe.runtime.compose.trusted_engine`),
    so the cache keeps its rows as they are.
    """

    def __init__(self, seed: int, deterministic: bool, who: str) -> None:
        self.seed, self.deterministic, self.who = seed, deterministic, who
        self.cache = FitnessCache()
        self.evaluations = 0
        self.fresh_populations = False

    def evaluate(self, evaluator: Any, genomes: np.ndarray, generation: int) -> np.ndarray:
        """The fitness of generation ``generation``'s genomes (0-based), as ``evaluator`` plays them."""
        seed = generation_seed(self.seed, generation)  # type: ignore[arg-type]
        if not self.deterministic:
            self.evaluations += len(genomes)
            return self._checked_fitness(self._evaluated(evaluator, genomes, seed, generation, None), len(genomes))
        found = self.cache.lookup(genomes)
        if found is None:  # two genomes' full hashes collided: exact keys this once
            return self._evaluate_by_bytes(evaluator, genomes, seed, generation)
        count = len(genomes) if found.fresh is None else len(found.fresh)
        if count:
            index = found.fresh
            if index is None:
                part = genomes
            else:  # the fresh genomes in one piece where they are one (the elitist first, the rest fresh)
                first, last = int(index[0]), int(index[-1])
                piece = last - first + 1 == count
                part = genomes[first:last + 1] if piece else genomes[index]
            values = self._checked_fitness(self._evaluated(evaluator, part, seed, generation, index), count)
            self.evaluations += count
        source = found.source
        if found.fresh is None:  # all fresh and distinct: in their order
            fitness = values
        elif source is None:  # all distinct, some cached
            fitness = np.empty(len(genomes), np.float64)
            if count and piece:
                fitness[first:last + 1] = values
            elif count:
                fitness[found.fresh] = values
            cached_values = self.cache.values
            if len(found.hits) > 8:
                fitness[found.hits] = cached_values[found.rows]
            else:
                for i, j in zip(found.hits, found.rows):  # a few (the elitists)
                    fitness[i] = cached_values[j]
        else:  # repeats
            cached = source >= 0
            fitness = np.empty(len(genomes), np.float64)
            fitness[cached] = self.cache.values[source[cached]]
            if count:
                fitness[~cached] = values[-1 - source[~cached]]
        # keep one generation: bounded memory. The rows as they are where the engine hands out a new array
        # each generation and never changes it, else copied; the values copied (an engine may change them)
        if found.distinct is None:
            rows = genomes if self.fresh_populations else genomes.copy()
            if found.sampled is not None:  # checked genomes, all told apart by the sample
                self.cache = FitnessCache.kept(rows, fitness.copy(), found.sampled, found.sampled_set)
            else:
                self.cache = FitnessCache(rows, fitness.copy())
        else:
            self.cache = FitnessCache(genomes[found.distinct], fitness[found.distinct])
        return fitness

    def outcome(self, evaluator: Any, genomes: np.ndarray, generation: int,
                wants: tuple[str, ...]) -> tuple[np.ndarray, Any]:
        """Fitness and :class:`~gaframe.contract.outcome.Outcome` of generation ``generation``'s genomes, for
        an engine that ``wants`` more than the fitness: every genome is played (the cache keeps fitness only)."""
        seed = generation_seed(self.seed, generation)  # type: ignore[arg-type]
        give = getattr(evaluator, "outcome", None)
        if give is None:
            raise GaframeError(f"evaluator {self.who} cannot give the engine what it wants ({', '.join(wants)}): "
                               f"it has no outcome(genomes, seed, wants) method; use --evaluator serial or "
                               f"processes")
        try:
            fitness, outcome = give(genomes, seed, wants)
        except PluginError as exc:
            where: dict[str, Any] = {"generation": generation + 1}
            genome = exc.where.pop("genome", None)
            if genome is not None:
                where["genome"] = genome
            located = exc.at(**where)
            raise (located.named(self.who) if exc.kind == "evaluator" else located) from exc.__cause__
        fitness = self._checked_fitness(fitness, len(genomes))
        self.evaluations += len(genomes)
        return fitness, outcome

    def _evaluate_by_bytes(self, evaluator: Any, genomes: np.ndarray, seed: int, generation: int) -> np.ndarray:
        """The fitness cache with exact bytes keys: where two genomes' hashes collide."""
        cache = {row.tobytes(): float(v) for row, v in zip(self.cache.rows, self.cache.values)}
        keys = [row.tobytes() for row in genomes]
        fresh: dict[bytes, int] = {}
        for i, key in enumerate(keys):
            if key not in cache and key not in fresh:
                fresh[key] = i
        if fresh:
            index = list(fresh.values())
            values = self._checked_fitness(self._evaluated(evaluator, genomes[index], seed, generation, index),
                                           len(fresh))
            cache.update(zip(fresh.keys(), values.tolist()))
            self.evaluations += len(fresh)
        fitness = np.array([cache[k] for k in keys], dtype=np.float64)
        first: dict[bytes, int] = {}
        for i, key in enumerate(keys):
            first.setdefault(key, i)
        distinct = list(first.values())
        self.cache = FitnessCache(genomes[distinct], fitness[distinct])
        return fitness

    def _evaluated(self, evaluator: Any, genomes: np.ndarray, seed: int, generation: int, index: Any) -> Any:
        """The evaluator's values; an error says which genome of the population, in which generation."""
        try:
            return evaluator.evaluate(genomes, seed)
        except PluginError as exc:
            where: dict[str, Any] = {"generation": generation + 1}  # as history.csv counts them
            genome = exc.where.pop("genome", None)
            if genome is not None:
                where["genome"] = int(index[genome]) if index is not None and 0 <= genome < len(index) else genome
            located = exc.at(**where)
            raise (located.named(self.who) if exc.kind == "evaluator" else located) from exc.__cause__

    def _checked_fitness(self, values: Any, count: int) -> np.ndarray:
        try:
            return check_fitness(values, count)
        except PluginError as exc:
            message = exc.message.removeprefix("must return ").replace("per episode", "per genome")
            raise PluginError("evaluator", f"evaluate() must return {message}",
                              self.who) from None

