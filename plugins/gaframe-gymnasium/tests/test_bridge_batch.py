"""The lockstep path through CartPole's own vector form is the reference path, faster.

CartPole-v1 is deterministic given the seed, so for the same seed the batch path must give
the reference path's columns and equal values: every table of a population starts from the
state the single environment reaches with that seed.
"""

import numpy as np
import pytest

from gaframe import Episodes, Problem, TableLayout, rollout
from gaframe.testing import check_batch, check_same_episodes
from gaframe_gymnasium.bridge import GymEnv
from gaframe_gymnasium.spaces import GymActions, GymAuto


@pytest.mark.parametrize("m", [1, 3])
@pytest.mark.parametrize("bits", [1, 2])
def test_the_batch_path_gives_the_reference_paths_episodes(bits, m):
    env = GymEnv(id="CartPole-v1", vector="on")  # lockstep for any number of tables
    perception, codec = GymAuto(env, bits=bits), GymActions(env)
    assert env.supports_batch(perception, codec)
    layout = TableLayout(perception.n, codec.k, m)
    tables = layout.decode(layout.random(60, np.random.default_rng(10 * bits + m)))
    for seed in (0, 7, 2**31 + 5):
        batch = env.rollout_batch(tables, seed=seed)
        reference = Episodes.stack([rollout(env, perception, t, codec, seed=seed) for t in tables])
        check_same_episodes(batch, reference)
    check_batch(env, perception, codec, layout=layout, seeds=(3, 4), deterministic=True)


def test_a_good_table_plays_to_the_step_cap_on_both_paths():
    env = GymEnv(id="CartPole-v1", max_steps=150, vector="on")
    perception, codec = GymAuto(env), GymActions(env)
    assert env.supports_batch(perception, codec)
    # the 16 tables that read only the pole: angle (bit 1) and angular velocity (bit 0)
    tables = np.stack([np.array([(rule >> ((code & 0b11) ^ 0b11)) & 1 for code in range(16)])[:, None]
                       for rule in range(16)])
    batch = env.rollout_batch(tables, seed=1)
    reference = Episodes.stack([rollout(env, perception, t, codec, seed=1) for t in tables])
    check_same_episodes(batch, reference)
    best = int(np.argmax(batch.steps))
    assert batch.steps[best] == 150 and batch.truncated[best] and not batch.terminated[best]
    assert batch.terminated.any()  # and others drop the pole on the way


def test_supports_batch_claims_only_what_it_plays():
    env = GymEnv(id="CartPole-v1")
    perception, codec = GymAuto(env), GymActions(env)

    class Shifted(GymAuto):
        def __call__(self, observation):
            return (super().__call__(observation) + 1) % 16

    assert not env.supports_batch(Shifted(env), codec)
    assert not GymEnv(id="CartPole-v1", vector="off").supports_batch(perception, codec)
    assert GymEnv(id="CartPole-v1", vector="on").supports_batch(perception, codec)
    mountain = GymEnv(id="MountainCar-v0")  # no vector form: one environment at a time
    assert not mountain.supports_batch(GymAuto(mountain), GymActions(mountain))


def test_auto_plays_a_small_population_one_at_a_time_inside_the_batch_path(monkeypatch):
    env = GymEnv(id="CartPole-v1")
    perception, codec = GymAuto(env), GymActions(env)
    assert env.supports_batch(perception, codec)
    monkeypatch.setattr(env, "_vector", lambda count: pytest.fail("lockstep used for 10 tables"))
    layout = TableLayout(perception.n, codec.k, 1)
    tables = layout.decode(layout.random(10, np.random.default_rng(0)))
    reference = Episodes.stack([rollout(env, perception, t, codec, seed=4) for t in tables])
    check_same_episodes(env.rollout_batch(tables, seed=4), reference)


@pytest.mark.filterwarnings("ignore:.*playing one episode at a time")
def test_the_kernel_gives_the_same_fitness_on_both_paths():
    def task(path):
        return Problem(env="gym", perception="gym-auto", codec="gym-actions", fitness="normalized-return",
                       series_length=1, options={"env": {"id": "CartPole-v1"}}, episodes=2, rollout=path).build()

    fast, slow = task("batch"), task("reference")
    assert fast.path == "batch" and slow.path == "reference"
    genomes = fast.layout.random(40, np.random.default_rng(0))
    assert np.array_equal(fast.evaluate(genomes, 11), slow.evaluate(genomes, 11))
