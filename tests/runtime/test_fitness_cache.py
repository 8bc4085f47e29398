"""The run's fitness cache against the plain definition: a deterministic game's genome seen this
generation or the last is not evaluated again, every other one is, once, and every genome gets its
own fitness, whatever mix of repeats, cached genomes and hash collisions a generation holds."""

import numpy as np
import pytest

import gaframe.runtime.cache as cache_module
from gaframe.runtime.cache import FitnessCache
from gaframe.runtime.config import RunConfig
from gaframe.runtime.evaluation import Evaluation
from gaframe.runtime.run import Run


class Counting:
    """Fitness a fixed function of the genome; records the genomes it was asked to evaluate."""

    def __init__(self):
        self.seen = []

    def evaluate(self, genomes, seed):
        self.seen.extend(bytes(g) for g in genomes)
        weights = np.arange(1, genomes.shape[1] + 1)
        return (genomes @ weights) / weights.sum()


def generations(rng, population, length, count):
    """Populations with repeats inside a generation and genomes carried over from the last one."""
    last = rng.integers(0, 2, (population, length), dtype=np.uint8)
    for _ in range(count):
        pop = rng.integers(0, 2, (population, length), dtype=np.uint8)
        kept = rng.random(population) < 0.3
        pop[kept] = last[rng.integers(0, population, kept.sum())]  # carried over
        twins = rng.random(population) < 0.2
        pop[twins] = pop[rng.integers(0, population, twins.sum())]  # repeated in this generation
        for i in np.flatnonzero(rng.random(population) < 0.2):  # one bit away from another genome
            source = last if rng.random() < 0.5 else pop
            pop[i] = source[rng.integers(0, population)]
            pop[i, rng.integers(0, length)] ^= 1
        if rng.random() < 0.15:  # now and then the last generation again, reordered: all cached
            pop = last[rng.permutation(population)]
        elif 2 ** length >= 4 * population and rng.random() < 0.3:  # now and then all fresh and distinct
            pop = rng.permutation(np.unique(rng.integers(0, 2, (population * 2, length), dtype=np.uint8),
                                            axis=0))[:population]
        yield pop
        last = pop


@pytest.mark.parametrize("length", [3, 16, 24, 200, 1000, 1001, 8192])
@pytest.mark.parametrize("buckets", [None, 3, 97])
@pytest.mark.parametrize("fresh", [True, False])
@pytest.mark.parametrize("packed", [False, True])
def test_the_cache_evaluates_exactly_the_genomes_not_seen_this_generation_or_the_last(length, buckets, fresh,
                                                                                     packed, monkeypatch):
    if packed:  # rows kept packed (as a large population's are), whatever their size
        monkeypatch.setattr(cache_module, "PACK_BYTES", 0)
    if buckets:  # the hashes in few buckets: collisions inside a generation (3), or mostly with the last one's
        for name in ("hashes", "sampled_hashes"):
            real = getattr(FitnessCache, name).__func__
            monkeypatch.setattr(FitnessCache, name, classmethod(
                lambda cls, rows, real=real: None if (h := real(cls, rows)) is None else h % np.uint64(buckets)))
    run = Run(RunConfig(env="maze", population=12, seed=1), write=False)
    assert run.deterministic and run.search.fresh_populations  # the maze, and the GA's engine
    evaluation = Evaluation(seed=1, deterministic=True, who="evaluator 'recorder'")  # the run's, alone
    evaluation.fresh_populations = fresh  # an engine that may change its arrays: the cache copies them
    evaluator, rng = Counting(), np.random.default_rng(length)
    previous: set[bytes] = set()
    for generation, pop in enumerate(generations(rng, 12, length, 25)):
        evaluator.seen.clear()
        before = evaluation.evaluations
        handed = pop.copy()
        fitness = evaluation.evaluate(evaluator, handed, generation)
        if not fresh:
            handed ^= 1  # the engine breeds the next generation in the same array
        keys = [bytes(g) for g in pop]
        expected_fresh = list(dict.fromkeys(k for k in keys if k not in previous))
        assert evaluator.seen == expected_fresh
        assert evaluation.evaluations - before == len(expected_fresh)
        assert np.array_equal(fitness, Counting().evaluate(pop, 0))
        previous = set(keys)


@pytest.mark.parametrize("length", [512, 1000, 8192])
def test_a_cache_kept_packed_finds_what_the_unpacked_one_finds(length, monkeypatch):
    """Large rows are kept packed (and read back packed from a checkpoint): the same sampled hashes, the
    same hits, the same bits out."""
    rng = np.random.default_rng(length)
    rows = rng.integers(0, 2, (40, length), dtype=np.uint8)
    plain = FitnessCache(rows, np.arange(40.0))
    monkeypatch.setattr(cache_module, "PACK_BYTES", 0)
    kept, restored = FitnessCache(rows, np.arange(40.0)), FitnessCache.from_packed(plain.packed(), np.arange(40.0),
                                                                                   length)
    hashed = FitnessCache.sampled_hashes(rows)
    assert np.array_equal(FitnessCache.sampled_hashes_packed(np.packbits(rows, axis=1), length), hashed) or (
        hashed is None and FitnessCache.sampled_hashes_packed(np.packbits(rows, axis=1), length) is None)
    asked = np.concatenate([rows[::3], rng.integers(0, 2, (9, length), dtype=np.uint8)])
    for cache in (kept, restored):
        assert cache._bits is None and np.array_equal(cache.rows, rows)
        assert np.array_equal(cache.packed(), np.packbits(rows, axis=1))
        found, expected = cache.lookup(asked), plain.lookup(asked)
        assert (found.hits, found.rows) == (expected.hits, expected.rows) and len(found.hits) == 14
