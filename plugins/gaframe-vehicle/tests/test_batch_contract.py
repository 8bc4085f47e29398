"""The batch path is the reference path, faster: the same columns with the same values.

On every built-in course, 50 random tables are played by ``rollout_batch`` and by
``gaframe.rollout`` (stacked with ``Episodes.stack``): the same info keys, and equal
steps, reward, terminated, truncated, visited and info values. ``supports_batch``
claims exactly the perception and codec the compiled kernel implements.
"""

import warnings

import numpy as np
import pytest

from gaframe import Episodes, GaframeDeprecationWarning, Problem, rollout
from gaframe.testing import check_same_episodes
from gaframe_vehicle.components import RangeSensors, Steering, TwoRangeSensors
from gaframe_vehicle.course import BUILTIN
from gaframe_vehicle.env import VehicleEnv

TABLES = 50


def random_tables(seed: int, m: int) -> np.ndarray:
    return np.random.default_rng(seed).integers(0, 1 << Steering.k, size=(TABLES, 1 << RangeSensors.n, m))


@pytest.mark.parametrize("m", [1, 3])
@pytest.mark.parametrize("course", BUILTIN)
def test_batch_path_gives_the_reference_paths_columns_and_values(course, m):
    env = VehicleEnv(course=course)
    perception, codec = RangeSensors(), Steering()
    tables = random_tables(seed=BUILTIN.index(course) * 10 + m, m=m)
    batch = env.rollout_batch(tables, seed=0)
    reference = Episodes.stack([rollout(env, perception, t, codec, seed=0) for t in tables])
    check_same_episodes(batch, reference)


@pytest.mark.parametrize("perception", [RangeSensors(), TwoRangeSensors()], ids=["range5", "range5x2"])
@pytest.mark.parametrize("course", BUILTIN)
def test_jittered_starts_give_the_same_columns_and_values_on_both_paths(course, perception):
    env = VehicleEnv(course=course, start_jitter=1.0, heading_jitter=60)
    tables = np.random.default_rng(BUILTIN.index(course)).integers(0, 4, size=(20, 1 << perception.n, 1))
    for seed in (1, 2024):
        batch = env.rollout_batch(tables, seed=seed)
        reference = Episodes.stack([rollout(env, perception, t, Steering(), seed=seed) for t in tables])
        check_same_episodes(batch, reference)


@pytest.mark.filterwarnings("ignore:.*playing one episode at a time")
def test_the_kernel_plays_jittered_starts_alike_on_both_paths_and_each_seed_its_own():
    options = {"course": "oval,pillars", "start_jitter": 1.0, "heading_jitter": 30}
    fast, reference = problem("batch", **options).build(), problem("reference", **options).build()
    assert fast.fast and not fast.deterministic and not reference.fast
    genomes = np.random.default_rng(3).integers(0, 2, size=(30, fast.layout.genome_length)).astype(np.uint8)
    one, other = fast.evaluate(genomes, 11), fast.evaluate(genomes, 12)
    assert np.array_equal(one, reference.evaluate(genomes, 11)) and np.array_equal(one, fast.evaluate(genomes, 11))
    assert not np.array_equal(one, other)


def problem(rollout_path: str, **env_options) -> Problem:
    return Problem(env="vehicle", perception="range5", codec="steering", fitness="progress", series_length=1,
                   options={"env": env_options}, rollout=rollout_path)


@pytest.mark.filterwarnings("ignore:.*playing one episode at a time")
def test_every_course_of_one_evaluation_is_played_alike():
    """All built-ins in one evaluation: the kernel builds one env per course, both paths agree on each."""
    fast = problem("batch", course=",".join(BUILTIN)).build()
    reference = problem("reference", course=",".join(BUILTIN)).build()
    assert [env.course.name for env in fast.envs] == list(BUILTIN)
    assert [fast.scenario_name(s) for s in range(fast.scenarios)] == [f"course {c}" for c in BUILTIN]
    for s in range(fast.scenarios):
        tables = random_tables(seed=100 + s, m=1)
        check_same_episodes(fast.episodes(tables, s, s), reference.episodes(tables, s, s))


def test_the_heading_is_the_reference_paths():
    env = VehicleEnv(course="oval")
    always_left = np.ones((1, 32, 1), dtype=np.int64)  # turns on the spot until it touches a wall
    batch = env.rollout_batch(always_left)
    reference = rollout(env, RangeSensors(), always_left[0], Steering())
    assert batch.info["heading"][0] == reference.info["heading"] == (env.course.start[2] + 30 * env.j) % 360


def test_record_codes_still_adds_the_codes():
    env = VehicleEnv(course="oval")
    tables = random_tables(seed=7, m=1)[:5]
    batch = env.rollout_batch(tables, record_codes=True)
    assert batch.info["codes"].shape == (5, env.cap)
    assert set(batch.info) - {"codes"} == set(env.rollout_batch(tables).info)


class Inverted(RangeSensors):
    """The same bits read the other way round: a behaviour the kernel does not implement."""

    def __call__(self, observation) -> int:
        return 31 - super().__call__(observation)


class Reversed(Steering):
    _turns = (0, -1, 1, 0)


def test_supports_batch_claims_exactly_its_own_perception_and_codec():
    env = VehicleEnv()
    assert env.supports_batch(RangeSensors(), Steering()) is True
    assert env.supports_batch(TwoRangeSensors(), Steering()) is True
    assert env.supports_batch(Inverted(), Steering()) is False
    assert env.supports_batch(RangeSensors(), Reversed()) is False
    maze = pytest.importorskip("gaframe_maze.components")
    assert env.supports_batch(maze.ItemDirection(), Steering()) is False
    assert env.supports_batch(RangeSensors(), maze.Moves()) is False


def test_the_kernel_plays_the_defaults_on_the_batch_path_without_a_deprecation():
    with warnings.catch_warnings():
        warnings.simplefilter("error", GaframeDeprecationWarning)
        task = Problem(env="vehicle", perception="range5", codec="steering", fitness="progress",
                       series_length=1).build()
    assert task.fast
