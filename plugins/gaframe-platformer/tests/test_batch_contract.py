"""The batch path is the reference path, faster: the same columns with the same values.

On every built-in level (and a generated one), 50 random tables are played by
``rollout_batch`` and by ``gaframe.rollout`` (stacked with ``Episodes.stack``): the
same info keys, and equal steps, reward, terminated, truncated, visited and info
values. ``supports_batch`` claims exactly the perception and codec ``simulate``
implements.
"""

import warnings

import numpy as np
import pytest

from gaframe import Episodes, GaframeDeprecationWarning, Problem, rollout
from gaframe.testing import check_same_episodes
from gaframe_platformer.components import Controls, GridAhead, GridSensors
from gaframe_platformer.env import PlatformerEnv
from gaframe_platformer.level import BUILTIN

TABLES = 50
LEVELS = [*BUILTIN, "generated"]


def random_tables(seed: int, m: int, k: int = Controls.k) -> np.ndarray:
    return np.random.default_rng(seed).integers(0, 1 << k, size=(TABLES, 1 << GridSensors.n, m))


@pytest.mark.parametrize("m", [1, 3])
@pytest.mark.parametrize("level", LEVELS)
def test_batch_path_gives_the_reference_paths_columns_and_values(level, m):
    env = PlatformerEnv(level=level, difficulty=4)
    perception, codec = GridSensors(), Controls()
    tables = random_tables(seed=LEVELS.index(level) * 10 + m, m=m)
    batch = env.rollout_batch(tables, seed=0)
    reference = Episodes.stack([rollout(env, perception, t, codec, seed=0) for t in tables])
    check_same_episodes(batch, reference)


@pytest.mark.parametrize("m", [1, 3])
@pytest.mark.parametrize("level", LEVELS)
def test_grid14_is_played_alike_by_both_paths_code_for_code(level, m):
    """grid14 (grid12, danger two columns right, on the ground): the same episodes and codes at every tick."""
    env = PlatformerEnv(level=level, difficulty=4)
    perception, codec = GridAhead(), Controls()
    assert env.supports_batch(perception, codec)
    rng = np.random.default_rng(LEVELS.index(level) * 10 + m + 900)
    tables = rng.integers(0, 4, size=(30, 1 << GridAhead.n, m))
    tables[:10] = rng.choice([1, 3, 3, 3], size=(10, 1 << GridAhead.n, m))  # walkers and jumpers that go far
    batch = env.rollout_batch(tables, seed=0, record_codes=True)
    reference = [rollout(env, perception, t, codec, seed=0, record=True) for t in tables]
    codes = batch.info.pop("codes")
    check_same_episodes(batch, Episodes.stack(reference))
    seen = set()
    for i, episode in enumerate(reference):
        ticks = [t["code"] for t in episode.trace[1:]]
        assert codes[i, :episode.steps].tolist() == ticks
        seen.update(ticks)
    assert {c & 1 for c in seen} == {0, 1}  # in the air and on the ground


def test_grid14_extends_grid12_by_two_bits():
    env = PlatformerEnv(level="gaps")
    obs, _ = env.reset()
    assert GridAhead()(obs) >> 2 == GridSensors()(obs) == int(obs)
    assert GridAhead()(obs) & 1 == 1  # it starts on the ground
    assert "on the ground" in GridAhead().describe(GridAhead()(obs))
    with pytest.raises(ValueError, match="grid14 reads the platformer's readings"):
        GridAhead()(5)
    from gaframe.testing import check_plugin

    check_plugin("perception", "grid14")


@pytest.mark.parametrize("m", [1, 3])
@pytest.mark.parametrize("level", LEVELS)
def test_running_is_played_alike_by_both_paths(level, m):
    """actions=run: 3-bit codes, 4-7 running; the batch path and the reference agree step for step."""
    env = PlatformerEnv(level=level, difficulty=4, actions="run")
    perception, codec = GridSensors(), Controls(env)
    assert codec.k == 3 and env.supports_batch(perception, codec)
    tables = random_tables(seed=LEVELS.index(level) * 10 + m + 500, m=m, k=3)
    tables[:10] = np.where(np.random.default_rng(m).random((10, 4096, m)) < 0.7, 5, 7)  # runners that go far
    batch = env.rollout_batch(tables, seed=0, record_codes=True)
    reference = [rollout(env, perception, t, codec, seed=0, record=True) for t in tables]
    codes = batch.info.pop("codes")
    check_same_episodes(batch, Episodes.stack(reference))
    for i, episode in enumerate(reference):  # the sensor code at every tick
        assert codes[i, :episode.steps].tolist() == [t["code"] for t in episode.trace[1:]]


def test_running_is_faster_and_walking_plays_as_before():
    walk, run = PlatformerEnv(), PlatformerEnv(actions="run")
    assert Controls(walk).k == 2 and Controls(walk).names == Controls().names
    right = np.full((1, 4096, 1), 1, dtype=np.int64)
    assert np.array_equal(walk.rollout_batch(right).info["x"], run.rollout_batch(right).info["x"])
    walk.reset()
    run.reset()
    for _ in range(10):
        walk.step(1)
        run.step(5)
    assert (walk.x - walk.x0, run.x - run.x0) == (10 * 3, 10 * 5)


def test_running_from_the_command_line_records_three_bit_actions(tmp_path):
    from gaframe.testing import invoke

    out = tmp_path / "run"
    result = invoke("run", "--env", "platformer", "--set", "actions=run", "--seed", "2", "--generations", "3",
                    "--out", out, "-q")
    assert result.code == 0, result.err
    import json

    elitist = json.loads((out / "elitist.json").read_text())
    assert elitist["layout"] == {"n": 12, "k": 3, "m": 1} and len(elitist["bits"]) == 4096 * 3
    assert 'actions = "run"' in (out / "config.toml").read_text()
    bad = invoke("run", "--env", "platformer", "--set", "actions=sprint", "--out", tmp_path / "bad")
    assert bad.code == 2 and "actions must be 'walk'" in bad.err and not (tmp_path / "bad").exists()


def problem(rollout_path: str, **env_options) -> Problem:
    return Problem(env="platformer", perception="grid12", codec="controls", fitness="paper-progress",
                   series_length=1, options={"env": env_options}, rollout=rollout_path)


@pytest.mark.filterwarnings("ignore:.*playing one episode at a time")
def test_every_level_of_one_evaluation_is_played_alike():
    """All built-ins in one evaluation: the kernel builds one env per level, both paths agree on each."""
    fast = problem("batch", level=",".join(BUILTIN)).build()
    reference = problem("reference", level=",".join(BUILTIN)).build()
    assert [env.level.name for env in fast.envs] == list(BUILTIN)
    assert [fast.scenario_name(s) for s in range(fast.scenarios)] == [f"level {name}" for name in BUILTIN]
    for s in range(fast.scenarios):
        tables = random_tables(seed=100 + s, m=1)
        tables[:10] = np.where(np.random.default_rng(s).random((10, 4096, 1)) < 0.8, 1, 3)  # runners that go far
        check_same_episodes(fast.episodes(tables, s, s), reference.episodes(tables, s, s))


def test_the_final_height_is_the_reference_paths():
    env = PlatformerEnv()
    jumper = np.full((1, 4096, 1), 2, dtype=np.int64)  # jumps on the spot until the step cap
    batch = env.rollout_batch(jumper)
    reference = rollout(env, GridSensors(), jumper[0], Controls())
    assert batch.info["y"][0] == reference.info["y"] == env.y
    assert batch.truncated[0] and reference.truncated


def test_record_codes_still_adds_the_codes():
    env = PlatformerEnv()
    tables = random_tables(seed=7, m=1)[:5]
    batch = env.rollout_batch(tables, record_codes=True)
    assert batch.info["codes"].shape == (5, env.cap)
    assert set(batch.info) - {"codes"} == set(env.rollout_batch(tables).info)


class Flipped(GridSensors):
    """Every bit the other way round: a behaviour ``simulate`` does not implement."""

    def __call__(self, observation) -> int:
        return 4095 - int(observation)


class Mirrored(Controls):
    def decode(self, code: int) -> int:
        return (1, 0, 2, 3)[code]  # left and right swapped


def test_supports_batch_claims_exactly_its_own_perception_and_codec():
    env = PlatformerEnv()
    assert env.supports_batch(GridSensors(), Controls()) is True
    assert env.supports_batch(GridAhead(), Controls()) is True
    assert env.supports_batch(Flipped(), Controls()) is False
    assert env.supports_batch(GridSensors(), Mirrored()) is False
    vehicle = pytest.importorskip("gaframe_vehicle.components")
    assert env.supports_batch(vehicle.RangeSensors(), Controls()) is False
    assert env.supports_batch(GridSensors(), vehicle.Steering()) is False


def test_the_kernel_plays_the_defaults_on_the_batch_path_without_a_deprecation():
    with warnings.catch_warnings():
        warnings.simplefilter("error", GaframeDeprecationWarning)
        task = Problem(env="platformer", perception="grid12", codec="controls", fitness="paper-progress",
                       series_length=1).build()
    assert task.fast


def test_the_kit_passes_the_running_game_and_its_codec():
    from gaframe.testing import check_plugin

    check_plugin("environment", "platformer", env_options={"actions": "run"})
    check_plugin("codec", "controls", env_options={"actions": "run"})
