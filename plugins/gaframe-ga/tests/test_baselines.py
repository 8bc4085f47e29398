"""The control engines: random search learns nothing from fitness; the (1+1) EA keeps the fitter of two."""

import numpy as np
import pytest

from gaframe import EngineSetup, GaframeError, TableLayout
from gaframe_ga.baselines import OnePlusOne, RandomSearch
from gaframe_ga.operators import BitFlip

LAYOUT = TableLayout(n=3, k=2, m=2)


def setup(population: int, seed: int = 0, rate: float = 0.3) -> EngineSetup:
    return EngineSetup(layout=LAYOUT, population=population, selection=None, crossover=None, mutation=BitFlip(),
                       crossover_rate=0.9, mutation_rate=rate, elitism=1, rng=np.random.default_rng(seed))


def test_random_search_draws_the_same_populations_whatever_the_fitness():
    a, b = RandomSearch(setup(10)), RandomSearch(setup(10))
    for _ in range(3):
        assert np.array_equal(a.ask(), b.ask())
        a.tell(np.zeros(10))
        b.tell(np.arange(10.0))
    assert a.generation == 3 and not np.array_equal(a.ask(), RandomSearch(setup(10, seed=1)).ask())


def test_one_plus_one_keeps_the_fitter_and_lets_the_mutant_win_ties():
    engine = OnePlusOne(setup(2))
    parent, mutant = engine.ask().copy()
    assert not np.array_equal(parent, mutant)
    engine.tell(np.array([1.0, 0.5]))  # the mutant is worse: the parent stays
    assert np.array_equal(engine.ask()[0], parent)
    mutant = engine.ask()[1].copy()
    engine.tell(np.array([1.0, 1.0]))  # a tie: the mutant drifts on
    assert np.array_equal(engine.ask()[0], mutant)


def test_one_plus_one_state_round_trips_and_needs_a_population_of_two():
    engine = OnePlusOne(setup(2, seed=3))
    engine.tell(np.array([0.0, 1.0]))
    copy = OnePlusOne(setup(2, seed=99))
    copy.restore(engine.state())
    engine.tell(np.array([1.0, 0.0]))
    copy.tell(np.array([1.0, 0.0]))
    assert np.array_equal(engine.ask(), copy.ask()) and copy.generation == 2
    with pytest.raises(GaframeError, match="run it with --population 2"):
        OnePlusOne(setup(10))


def test_the_controls_run_through_the_kernel_with_their_budget(tmp_path):
    from gaframe.runtime.config import RunConfig
    from gaframe.runtime.run import Run

    one = Run(RunConfig(env="maze", series_length=5, engine="one-plus-one", population=2, generations=200,
                        evaluator="serial", seed=1), write=False).execute()
    assert one.evaluations <= 201  # the parent's fitness is cached: one new table a generation
    rand = Run(RunConfig(env="maze", series_length=5, engine="random-sampling", population=50, generations=4,
                         evaluator="serial", seed=1), write=False).execute()
    assert rand.evaluations == 200
