"""The generational engine through its ask/tell API."""

import json

import numpy as np
import pytest

from gaframe import EngineSetup, GaframeError, TableLayout
from gaframe_ga.engine import GenerationalGA
from gaframe_ga.operators import BitFlip, OnePoint
from gaframe_selection.schemes import Tournament


LAYOUT = TableLayout(6, 2, 1)


def engine(seed=0, **kw):
    args = dict(layout=LAYOUT, population=40, selection=Tournament(3), crossover=OnePoint(), mutation=BitFlip(),
                crossover_rate=0.9, mutation_rate=0.05, elitism=1, rng=np.random.default_rng(seed))
    args.update(kw)
    return GenerationalGA(EngineSetup(**args))


def onemax(pop):
    return pop.mean(axis=1)


def test_ask_gives_the_population_as_bits():
    e = engine()
    pop = e.ask()
    assert pop.shape == (40, 128) and pop.dtype == np.uint8 and set(np.unique(pop)) <= {0, 1}


def test_onemax_improves_and_the_elitist_never_gets_worse():
    e = engine()
    best = []
    for _ in range(60):
        f = onemax(e.ask())
        best.append(f.max())
        e.tell(f)
    assert all(b2 >= b1 for b1, b2 in zip(best, best[1:]))
    assert best[-1] > best[0] + 0.2 and e.generation == 60


def test_elitism_copies_the_best_unchanged():
    e = engine(elitism=3)
    pop = e.ask().copy()
    f = onemax(pop)
    e.tell(f)
    top = pop[np.argsort(-f, kind="stable")[:3]]
    assert np.array_equal(e.ask()[:3], top)


def test_same_seed_same_populations():
    def populations(seed):
        e = engine(seed=seed)
        out = []
        for _ in range(5):
            out.append(e.ask().copy())
            e.tell(onemax(out[-1]))
        return np.stack(out + [e.ask().copy()])

    a, b = populations(7), populations(7)
    assert np.array_equal(a, b)
    assert not np.array_equal(a[-1], a[0])  # they were bred: the last is not the first again
    other = populations(8)
    assert not np.array_equal(other[0], a[0]) and not np.array_equal(other[-1], a[-1])


def test_state_round_trips_through_plain_data():
    a = engine(seed=3)
    for _ in range(4):
        a.tell(onemax(a.ask()))
    state = a.state()
    meta = json.loads(json.dumps({k: v for k, v in state.items() if not isinstance(v, np.ndarray)}))
    b = engine(seed=99)
    b.restore({**meta, "population": state["population"]})
    for _ in range(4):
        a.tell(onemax(a.ask()))
        b.tell(onemax(b.ask()))
    assert np.array_equal(a.ask(), b.ask()) and b.generation == 8


def test_no_crossover_and_no_mutation_only_select():
    e = engine(crossover_rate=0.0, mutation_rate=0.0, elitism=0)
    pop = e.ask().copy()
    e.tell(onemax(pop))
    rows = {r.tobytes() for r in pop}
    assert all(r.tobytes() in rows for r in e.ask())


@pytest.mark.parametrize("kw, message", [({"population": 1}, "population must be >= 2"),
                                         ({"elitism": 40}, "elitism must be in")])
def test_bad_settings_are_refused(kw, message):
    with pytest.raises(GaframeError, match=message):
        engine(**kw)


def test_tell_needs_one_fitness_per_genome():
    with pytest.raises(GaframeError, match="needs 40 fitness values"):
        engine().tell(np.zeros(39))


@pytest.mark.parametrize("population, elitism", [(41, 1), (40, 2), (40, 0)])
def test_breeding_a_block_at_a_time_gives_the_same_children(monkeypatch, population, elitism):
    """A large population is bred in blocks of pairs (bounded scratch arrays), from a packed copy of itself;
    the children, and the random stream after them, are those of one block from the population itself,
    whatever the block size (an odd last pair included)."""
    import gaframe_ga.engine as module

    def generations(block_bytes, pack_bytes=module.PACK_BYTES):
        monkeypatch.setattr(module, "BLOCK_BYTES", block_bytes)
        monkeypatch.setattr(module, "PACK_BYTES", pack_bytes)
        e = engine(seed=3, population=population, elitism=elitism)
        seen = []
        for _ in range(4):
            pop = e.ask()
            seen.append(pop.copy())
            e.tell(onemax(pop))
        return seen, e.rng.random()

    whole, after = generations(module.BLOCK_BYTES)
    for block_bytes in (128, 128 * 3, 128 * 7):  # 1, 3 and 7 pairs a block of 128-bit tables
        for pack_bytes in (module.PACK_BYTES, 0):  # 0: bred from a packed copy of the parents, as 100,000 are
            blocked, later = generations(block_bytes, pack_bytes)
            assert all(np.array_equal(x, y) for x, y in zip(whole, blocked)) and later == after


def test_an_operators_error_while_breeding_from_packed_parents_leaves_the_population_as_it_was(monkeypatch):
    """A large population is let go of while the next one is bred from a packed copy; a user's mutation that
    raises leaves the engine with the population it had (a resumed or inspected engine still has it)."""
    import gaframe_ga.engine as module

    def broken(genomes, rate, rng, layout):
        raise ValueError("broken mutation")

    monkeypatch.setattr(module, "PACK_BYTES", 0)
    e = engine(seed=4, mutation=broken)
    before = e.ask().copy()
    with pytest.raises(ValueError, match="broken mutation"):
        e.tell(onemax(before))
    assert np.array_equal(e.population, before) and e.generation == 0
