"""Selection schemes: valid indices, determinism, and a preference for the fitter."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gaframe import GaframeError
from gaframe.testing import check_plugin, check_selection
from gaframe_selection.schemes import Rank, Roulette, Tournament, Truncation

SCHEMES = [Roulette(), Tournament(3), Tournament(1), Rank(), Rank(1.5), Truncation(0.3)]


@settings(max_examples=80, deadline=None)
@given(fitness=st.lists(st.floats(0, 1, allow_nan=False), min_size=1, max_size=60),
       count=st.integers(0, 200), seed=st.integers(0, 2**32 - 1), which=st.integers(0, len(SCHEMES) - 1))
def test_only_valid_indices_of_the_requested_count(fitness, count, seed, which):
    picks = np.asarray(SCHEMES[which](np.array(fitness), count, np.random.default_rng(seed)))
    assert picks.shape == (count,)
    assert count == 0 or (picks.min() >= 0 and picks.max() < len(fitness))


@pytest.mark.parametrize("scheme", [Roulette(), Tournament(3), Rank(), Truncation()])
def test_fitter_individuals_are_picked_more_often(scheme):
    fitness = np.linspace(0, 1, 20)
    picks = scheme(fitness, 20_000, np.random.default_rng(0))
    counts = np.bincount(picks, minlength=20)
    assert counts[-5:].sum() > counts[:5].sum() * 2
    assert fitness[picks].mean() > fitness.mean() + 0.1


def test_roulette_is_proportionate():
    fitness = np.array([1.0, 3.0, 0.0, 4.0])
    counts = np.bincount(Roulette()(fitness, 80_000, np.random.default_rng(1)), minlength=4) / 80_000
    assert np.allclose(counts, fitness / fitness.sum(), atol=0.01) and counts[2] == 0


def test_roulette_with_all_zero_fitness_is_uniform():
    counts = np.bincount(Roulette()(np.zeros(4), 40_000, np.random.default_rng(2)), minlength=4) / 40_000
    assert np.allclose(counts, 0.25, atol=0.02)


def test_tournament_of_one_is_uniform_and_of_n_prefers_the_best():
    fitness = np.arange(10.0)
    counts = np.bincount(Tournament(1)(fitness, 50_000, np.random.default_rng(3)), minlength=10) / 50_000
    assert np.allclose(counts, 0.1, atol=0.01)
    # size 3: P(best wins) = 1 - (9/10)^3
    best = (Tournament(3)(fitness, 50_000, np.random.default_rng(3)) == 9).mean()
    assert abs(best - (1 - 0.9**3)) < 0.01


def test_truncation_picks_only_the_top_fraction():
    picks = Truncation(0.2)(np.arange(50.0), 5000, np.random.default_rng(4))
    assert set(np.unique(picks)) == set(range(40, 50))


def test_rank_ignores_the_scale_of_fitness():
    a = Rank()(np.array([0.1, 0.2, 0.3]), 100, np.random.default_rng(5))
    b = Rank()(np.array([1.0, 100.0, 1e6]), 100, np.random.default_rng(5))
    assert np.array_equal(a, b)


@pytest.mark.parametrize("make, message", [(lambda: Tournament(0), "size must be an integer >= 1"),
                                           (lambda: Rank(3.0), "pressure must be in"),
                                           (lambda: Truncation(0.0), "fraction must be in")])
def test_bad_options_are_refused(make, message):
    with pytest.raises(GaframeError, match=message):
        make()


@pytest.mark.parametrize("name", ["roulette", "tournament", "rank", "truncation"])
def test_registered_schemes_pass_the_conformance_check(name):
    check_plugin("selection", name)


def test_conformance_check_catches_a_scheme_that_prefers_the_worst():
    def worst(fitness, count, rng):
        return np.full(count, int(np.argmin(fitness)))

    with pytest.raises(AssertionError, match="must prefer the fitter"):
        check_selection(worst)
