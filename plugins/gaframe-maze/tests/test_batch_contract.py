"""The batch path is the reference path, faster: the same columns with the same values.

On every built-in map (and a generated one), 50 random tables are played by
``rollout_batch`` and by ``gaframe.rollout`` (stacked with ``Episodes.stack``): the
same info keys, and equal steps, reward, terminated, truncated, visited and info
values. ``supports_batch`` claims exactly the perception and codec the lockstep
numpy code implements.
"""

import warnings

import numpy as np
import pytest

from gaframe import Episodes, GaframeDeprecationWarning, Problem, rollout
from gaframe.testing import check_same_episodes
from gaframe_maze.components import ItemDirection, Moves
from gaframe_maze.env import MazeEnv
from gaframe_maze.maze_map import BUILTIN

TABLES = 50
MAPS = [*BUILTIN, "generated"]


def random_tables(seed: int, m: int) -> np.ndarray:
    return np.random.default_rng(seed).integers(0, 1 << Moves.k, size=(TABLES, 1 << ItemDirection.n, m))


@pytest.mark.parametrize("m", [1, 4])
@pytest.mark.parametrize("name", MAPS)
def test_batch_path_gives_the_reference_paths_columns_and_values(name, m):
    env = MazeEnv(map=name)
    perception, codec = ItemDirection(), Moves()
    tables = random_tables(seed=MAPS.index(name) * 10 + m, m=m)
    batch = env.rollout_batch(tables, seed=0)
    reference = Episodes.stack([rollout(env, perception, t, codec, seed=0) for t in tables])
    check_same_episodes(batch, reference)


def problem(rollout_path: str, **env_options) -> Problem:
    return Problem(env="maze", perception="item-direction", codec="moves", fitness="items", series_length=4,
                   options={"env": env_options}, rollout=rollout_path)


@pytest.mark.filterwarnings("ignore:.*playing one episode at a time")
def test_every_map_of_one_evaluation_is_played_alike():
    """All built-ins in one evaluation: the kernel builds one env per map, both paths agree on each."""
    fast = problem("batch", map=",".join(BUILTIN)).build()
    reference = problem("reference", map=",".join(BUILTIN)).build()
    assert [env.map.name for env in fast.envs] == list(BUILTIN)
    assert [fast.scenario_name(s) for s in range(fast.scenarios)] == [f"map {name}" for name in BUILTIN]
    for s in range(fast.scenarios):
        tables = random_tables(seed=100 + s, m=4)
        check_same_episodes(fast.episodes(tables, s, s), reference.episodes(tables, s, s))


class Mirrored(ItemDirection):
    """Left and right swapped: a behaviour the batch path does not implement."""

    def __call__(self, observation) -> int:
        r, c, tr, tc = observation
        return super().__call__((r, -c, tr, -tc))


class Rotated(Moves):
    def decode(self, code: int) -> int:
        return (int(code) + 1) % 4


def test_supports_batch_claims_exactly_its_own_perception_and_codec():
    env = MazeEnv()
    assert env.supports_batch(ItemDirection(), Moves()) is True
    assert env.supports_batch(Mirrored(), Moves()) is False
    assert env.supports_batch(ItemDirection(), Rotated()) is False
    vehicle = pytest.importorskip("gaframe_vehicle.components")
    assert env.supports_batch(vehicle.RangeSensors(), Moves()) is False
    assert env.supports_batch(ItemDirection(), vehicle.Steering()) is False


def test_the_kernel_plays_the_defaults_on_the_batch_path_without_a_deprecation():
    with warnings.catch_warnings():
        warnings.simplefilter("error", GaframeDeprecationWarning)
        task = Problem(env="maze", perception="item-direction", codec="moves", fitness="items",
                       series_length=4).build()
    assert task.fast
