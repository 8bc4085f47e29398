"""What an engine may see besides the fitness: the Outcome, its checks, and the kernel's refusal of an
evaluator that cannot give it."""

import numpy as np
import pytest

from gaframe import GaframeError, Outcome, PluginError
from gaframe.contract.outcome import WANTS, check_behaviour, engine_wants
from gaframe.runtime.evaluation import Evaluation


class Wanting:
    wants = ("usage", "behaviour")

    def observe(self, outcome):
        self.seen = outcome


def test_wants_are_read_in_the_kernels_order_and_checked():
    assert engine_wants(Wanting(), "e") == ("behaviour", "usage")
    assert engine_wants(object(), "e") == ()  # an engine that asks for nothing

    class Unknown(Wanting):
        wants = ("behaviour", "gradients")

    with pytest.raises(PluginError, match="wants 'gradients', which the kernel does not give"):
        engine_wants(Unknown(), "e")

    class Blind:
        wants = ("behaviour",)

    with pytest.raises(PluginError, match="has no observe\\(outcome\\) method"):
        engine_wants(Blind(), "e")

    class Text(Wanting):
        wants = "behaviour"

    with pytest.raises(PluginError, match="wants must be a tuple of " + ", ".join(WANTS)):
        engine_wants(Text(), "e")


def test_a_behaviour_is_one_finite_row_per_episode():
    assert check_behaviour([1.0, 2.0], 2, "g").shape == (2, 1)  # one number an episode: one column
    with pytest.raises(PluginError, match="must return shape \\(3, d\\)"):
        check_behaviour(np.zeros((2, 4)), 3, "g")
    with pytest.raises(PluginError, match="not finite"):
        check_behaviour([[0.0], [np.inf]], 2, "g")
    with pytest.raises(PluginError, match="array of numbers"):
        check_behaviour([["a"], ["b"]], 2, "g")


def test_the_outcomes_of_chunks_join_in_order():
    a = Outcome(behaviour=np.zeros((2, 3)), usage=np.ones((2, 4)), info={"x": np.array([1.0, 2.0]), "y": np.ones(2)})
    b = Outcome(behaviour=np.ones((1, 3)), usage=np.zeros((1, 4)), info={"x": np.array([3.0])})
    joined = Outcome.concatenate([a, b])
    assert joined.behaviour.shape == (3, 3) and joined.behaviour[2].tolist() == [1.0, 1.0, 1.0]
    assert joined.usage.shape == (3, 4) and joined.info["x"].tolist() == [1.0, 2.0, 3.0]
    assert "y" not in joined.info  # a column only one chunk has is not joined
    assert Outcome.concatenate([Outcome(), Outcome()]).behaviour is None


def test_an_evaluator_without_an_outcome_is_one_clear_error():
    class FitnessOnly:  # a third-party evaluator written before engines could see more
        def evaluate(self, genomes, seed):
            return np.zeros(len(genomes))

    evaluation = Evaluation(seed=1, deterministic=True, who="evaluator 'mine' (mine 1.0)")
    with pytest.raises(GaframeError, match="evaluator 'mine' \\(mine 1.0\\) cannot give the engine what it wants "
                                           "\\(behaviour\\): it has no outcome"):
        evaluation.outcome(FitnessOnly(), np.zeros((3, 8), np.uint8), 0, ("behaviour",))


def test_a_games_credit_is_checked_and_the_kernels_is_the_fitness_of_the_episodes_that_read_an_entry():
    from gaframe.contract.outcome import check_credit, episode_credit, table_credit

    assert check_credit([[1.0, np.nan]], 1, 2, "g").shape == (1, 2)  # NaN: not known
    with pytest.raises(PluginError, match=r"credit\(episodes\) must return shape \(1, 2\), one row per episode"):
        check_credit([[1.0]], 1, 2, "g")
    with pytest.raises(PluginError, match="infinite value"):
        check_credit([[np.inf, 0.0]], 1, 2, "g")
    with pytest.raises(PluginError, match="array of numbers"):
        check_credit([["a", "b"]], 1, 2, "g")
    first = episode_credit(np.array([0.5, 1.0]), np.array([[True, False], [False, False]]))
    np.testing.assert_array_equal(first, [[0.5, np.nan], [np.nan, np.nan]])
    second = episode_credit(np.array([0.25, 1.0]), np.array([[True, True], [False, False]]))
    # over a table's episodes: the mean of the known ones, NaN where none knew
    np.testing.assert_array_equal(table_credit([first, second]), [[0.375, 0.25], [np.nan, np.nan]])
    joined = Outcome.concatenate([Outcome(credit=first), Outcome(credit=second)])
    assert joined.credit.shape == (4, 2)
