"""The exact path: a toy-text environment's transition table scores a whole population in one pass.

Where the environment is deterministic with one start it must give the one episode the reference
path plays; where it is not, the expectation that many sampled episodes approach; and a run on it
is decided on that exact value (``solved_on = "exact"``), with no held-out seeds spent.
"""

import json

import numpy as np
import pytest

from gaframe import Episodes, GaframeError, TableLayout, rollout
from gaframe.testing import invoke
from gaframe_gymnasium.bridge import GymEnv
from gaframe_gymnasium.fitness import NormalizedReturn, Success
from gaframe_gymnasium.spaces import GymActions, GymAuto


def _population(env, count, seed):
    perception, codec = GymAuto(env), GymActions(env)
    assert env.supports_batch(perception, codec) and env.batch_exact
    layout = TableLayout(perception.n, codec.k, 1)
    return perception, codec, layout.decode(layout.random(count, np.random.default_rng(seed)))


@pytest.mark.parametrize("id, kwargs", [("FrozenLake-v1", {"is_slippery": False}),
                                        ("FrozenLake8x8-v1", {"is_slippery": False}),
                                        ("CliffWalking-v1", {})])
def test_on_a_deterministic_grid_the_exact_episode_is_the_played_one(id, kwargs):
    env = GymEnv(id=id, **kwargs)
    perception, codec, tables = _population(env, 60, 3)
    exact = env.rollout_batch(tables, seed=0)
    reference = Episodes.stack([rollout(env, perception, t, codec, seed=0) for t in tables])
    np.testing.assert_allclose(exact.reward, reference.reward)
    np.testing.assert_array_equal(exact.steps, reference.steps)
    np.testing.assert_array_equal(exact.terminated, reference.terminated)
    np.testing.assert_array_equal(exact.truncated, reference.truncated)
    np.testing.assert_array_equal(exact.visited, reference.visited)
    for fitness in (NormalizedReturn(env), Success(), Success("any")):
        np.testing.assert_allclose(fitness(exact), fitness(reference))


def test_a_cliff_walk_that_reaches_the_goal_scores_its_length():
    env = GymEnv(id="CliffWalking-v1")
    perception, codec, _ = _population(env, 1, 0)
    up, right, down = 0, 1, 2
    table = np.full((64, 1), right)
    table[36] = up  # the start (row 3, col 0): up, along row 2 to its end, then down to the goal
    table[35] = down
    episode = env.rollout_batch(table[None], seed=0)
    assert episode.reward[0] == -13 and episode.steps[0] == 13 and episode.terminated[0]
    assert NormalizedReturn(env)(episode)[0] == 1.0


def test_on_a_slippery_lake_the_exact_value_is_what_many_episodes_approach():
    env = GymEnv(id="FrozenLake-v1", exact="off")  # sampled, one at a time
    exact_env = GymEnv(id="FrozenLake-v1")
    perception, codec, tables = _population(exact_env, 4, 11)
    exact = exact_env.rollout_batch(tables, seed=0)
    for i, table in enumerate(tables):
        returns = np.array([rollout(env, perception, table, codec, seed=s).reward for s in range(3000)])
        error = returns.std() / np.sqrt(len(returns))
        assert abs(returns.mean() - exact.reward[i]) <= 4 * error + 1e-9
        assert exact.info["goal"][i] == pytest.approx(exact.reward[i])  # FrozenLake: reward 1 at the goal only


def test_taxis_exact_value_is_the_mean_over_its_starts():
    env = GymEnv(id="Taxi-v4")
    perception, codec, tables = _population(env, 3, 5)
    exact = env.rollout_batch(tables, seed=0)
    starts = np.flatnonzero(env.unwrapped.initial_state_distrib)
    assert len(starts) == 300
    for i, table in enumerate(tables):
        total = 0.0
        for start in starts:  # every start, played from that state: Taxi's moves are deterministic
            observation, _ = env.reset(seed=0)
            env.unwrapped.s = int(start)
            observation, reward_sum = int(start), 0.0
            for _ in range(env.cap):
                observation, reward, terminated, truncated, _ = env.step(int(codec.decode(table[perception(observation), 0])))
                reward_sum += reward
                if terminated or truncated:
                    break
            total += reward_sum
        assert exact.reward[i] == pytest.approx(total / len(starts))


def test_the_exact_path_needs_a_transition_table_and_says_so():
    with pytest.raises(GaframeError, match="exact=on, but CartPole-v1 publishes no transition table"):
        GymEnv(id="CartPole-v1", exact="on")
    with pytest.raises(GaframeError, match="exact must be 'auto', 'on' or 'off'"):
        GymEnv(id="Taxi-v4", exact="yes")
    env = GymEnv(id="FrozenLake-v1", exact="off")
    assert not env.supports_batch(GymAuto(env), GymActions(env)) and not env.batch_exact


def test_a_run_on_a_slippery_lake_is_decided_on_the_exact_value(tmp_path):
    out = tmp_path / "lake"
    code, out_text, err = invoke("run", "--env", "gym", "--set", "id=FrozenLake-v1", "--generations", "20",
                                 "--seed", "2", "--target", "0.7", "--out", str(out))
    assert code == 0, err
    record = json.loads((out / "result.json").read_text())
    assert record["solved_on"] == "exact" and record["deterministic"] and record["evaluation_path"] == "batch"
    assert record["confirmation_evaluations"] == 0 and record["validation_fitness"] is None
    assert record["solved"] == (record["best_fitness"] >= 0.7)
    code, _, err = invoke("run", "--env", "gym", "--set", "id=FrozenLake-v1", "--set", "exact=off",
                          "--generations", "2", "--seed", "2", "--out", str(tmp_path / "sampled"))
    assert code == 0, err
    assert json.loads((tmp_path / "sampled" / "result.json").read_text())["solved_on"] == "held-out"


@pytest.mark.parametrize("id, kwargs, cap", [("Taxi-v4", {}, 200), ("CliffWalking-v1", {}, 37),
                                             ("FrozenLake-v1", {}, 100),
                                             ("FrozenLake8x8-v1", {"is_slippery": False}, 64)])
def test_each_states_value_is_the_return_from_it_and_the_start_distributions_is_the_fitness(id, kwargs, cap):
    from gaframe_gymnasium.mdp import KnownMDP

    env = GymEnv(id=id, max_steps=cap, **kwargs)
    mdp = KnownMDP(env.unwrapped, cap)
    policies = np.random.default_rng(5).integers(0, mdp.actions, size=(4, mdp.states))
    values = mdp.values(policies)
    np.testing.assert_allclose(values @ mdp.start, mdp.play(policies)["reward"])
    P = env.unwrapped.P  # the cap's backups, one state at a time, from the environment's own table
    backed = np.zeros((4, mdp.states))
    for _ in range(cap):
        backed = np.array([[sum(p * (r + (0.0 if done else backed[n, s2]))
                                for p, s2, r, done in P[s][policies[n, s]]) for s in range(mdp.states)]
                           for n in range(4)])
    np.testing.assert_allclose(values, backed)
