"""The codec `gym-actions` on every action space it encodes: Discrete (any start), MultiBinary,
MultiDiscrete and a bounded Box (bins= per dimension), with real Gymnasium spaces and environments."""

import json

import numpy as np
import pytest
from gymnasium import spaces

from gaframe import GaframeError
from gaframe.testing import check_codec, invoke

from gaframe_gymnasium.bridge import GymEnv
from gaframe_gymnasium.spaces import GymActions


class Space:
    """A stand-in game holding only an action space (what the codec reads)."""

    def __init__(self, space):
        self.action_space, self.id = space, "test-space"


def every_action(codec):
    return [codec.decode(c) for c in range(1 << codec.k)]


def test_a_discrete_space_that_starts_elsewhere_plays_its_own_actions():
    codec = GymActions(Space(spaces.Discrete(3, start=-1)))
    check_codec(codec)
    assert codec.k == 2 and every_action(codec) == [-1, 0, 1, -1]  # the spare code plays code % 3


def test_multidiscrete_is_one_field_per_dimension_first_dimension_first():
    space = spaces.MultiDiscrete([3, 2, 5], start=[1, 0, -2])
    codec = GymActions(Space(space))
    check_codec(codec)
    assert codec.k == 2 + 1 + 3
    assert np.array_equal(codec.decode(0), [1, 0, -2])
    assert np.array_equal(codec.decode(0b10_1_011), [3, 1, 1])
    assert np.array_equal(codec.decode(0b11_0_111), [1, 0, 0])  # spare codes wrap: 3 % 3, 7 % 5
    assert all(a in space for a in every_action(codec))


def test_a_box_plays_evenly_spaced_values_between_its_bounds():
    env = GymEnv(id="Pendulum-v1")
    codec = GymActions(env)  # bins=5 by default
    check_codec(codec)
    assert codec.k == 3
    assert [float(a[0]) for a in every_action(codec)[:5]] == [-2.0, -1.0, 0.0, 1.0, 2.0]
    assert all(a in env.action_space for a in every_action(codec))
    box = spaces.Box(low=np.array([0.0, -1.0]), high=np.array([1.0, 1.0]), dtype=np.float64)
    two = GymActions(Space(box), bins=[2, 3])
    assert two.k == 1 + 2 and np.allclose(two.decode(0b1_10), [1.0, 1.0]) and np.allclose(two.decode(0b0_01), [0, 0])


@pytest.mark.parametrize("space, bins, said", [
    (spaces.Box(low=-np.inf, high=np.inf, shape=(1,)), 5, "infinite bound"),
    (spaces.Box(low=-1.0, high=1.0, shape=(2,)), [3], "a list of 2 of them"),
    (spaces.Box(low=-1.0, high=1.0, shape=(1,)), 1, "bins must be an integer >= 2"),
    (spaces.Box(low=-1.0, high=1.0, shape=(6,)), 9, "more than 16"),
])
def test_a_box_the_codec_cannot_play_is_one_line(space, bins, said):
    with pytest.raises(GaframeError, match=said):
        GymActions(Space(space), bins=bins)


def test_a_continuous_task_runs_from_the_command_line(tmp_path):
    result = invoke("run", "--env", "gym", "--set", "id=MountainCarContinuous-v0", "--set", "codec.bins=3",
                    "--generations", "2", "--population", "10", "--seed", "1", "--validation", "2",
                    "--evaluator", "serial", "--quiet", "--out", tmp_path / "run")
    assert result.code == 0, result.err
    config = (tmp_path / "run" / "config.toml").read_text()
    assert "[options.codec]" in config and "bins = 3" in config
    assert (tmp_path / "run" / "elitist.json").exists()


UNBOUNDED = '''
import gymnasium as gym
import numpy as np
from gymnasium import spaces


class Drift(gym.Env):
    """Any push, no bounds: an action space the codec cannot cut into bins."""

    def __init__(self):
        self.observation_space = spaces.Discrete(2)
        self.action_space = spaces.Box(low=-np.inf, high=np.inf, shape=(1,), dtype=np.float32)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        return 0, {}

    def step(self, action):
        return 1, 0.0, True, False, {}


gym.register(id="Drift-v0", entry_point=Drift)
'''


def test_an_action_space_the_codec_cannot_encode_is_one_line(tmp_path, monkeypatch):
    (tmp_path / "drift_world.py").write_text(UNBOUNDED)
    monkeypatch.syspath_prepend(str(tmp_path))
    result = invoke("run", "--env", "gym", "--set", "id=drift_world:Drift-v0", "--set", "fitness.high=1",
                    "--out", tmp_path / "x")
    assert result.code == 2 and len(result.err.strip().splitlines()) == 1, result.err
    assert "codec 'gym-actions'" in result.err and "has an infinite bound" in result.err
    assert not (tmp_path / "x").exists()


def test_rollout_batch_where_the_bridge_has_none_says_what_is_missing(tmp_path):
    result = invoke("run", "--env", "gym", "--set", "id=FrozenLake-v1", "--set", "exact=off", "--rollout", "batch",
                    "--out", tmp_path / "x")
    assert result.code == 2 and len(result.err.strip().splitlines()) == 1
    assert "FrozenLake-v1 has no vector form the bridge can start in the single environment's state" in result.err
    result = invoke("run", "--env", "gym", "--set", "id=CartPole-v1", "--set", "vector=off", "--rollout", "batch",
                    "--out", tmp_path / "x")
    assert "vector=off; use --rollout auto or reference" in result.err and not (tmp_path / "x").exists()


def test_an_episode_over_the_step_limit_names_the_bridges_own_cap(tmp_path):
    result = invoke("run", "--env", "gym", "--set", "id=CliffWalking-v1", "--set", "exact=off", "--max-steps", "50",
                    "--population", "10", "--generations", "1", "--evaluator", "serial", "--out", tmp_path / "x")
    assert result.code == 2
    assert "raise the limit with --max-steps N, or end the game's episodes sooner with --set max_steps=N" in result.err


@pytest.mark.parametrize("options, said", [
    (["--set", "id=FrozenLake-v1", "--set", "is_slippery=false", "--generations", "60", "--seed", "2"],
     "gym FrozenLake-v1: 6 steps, return 1, reached the goal"),
    (["--set", "id=CliffWalking-v1", "--generations", "1", "--population", "10", "--seed", "2"],
     "gym CliffWalking-v1: 200 steps, return -200, cut at the step cap"),
])
def test_a_toy_text_run_draws_the_elitists_path_on_its_grid(tmp_path, options, said):
    from PIL import Image

    result = invoke("run", "--env", "gym", *options, "--evaluator", "serial", "--quiet", "--out", tmp_path / "r")
    assert result.code == 0, result.err
    picture = Image.open(tmp_path / "r" / "trajectory.png")
    assert json.loads(picture.text["panels"]) == [said]
    # the path is drawn: the path's red is on the picture
    assert (np.asarray(picture.convert("RGB")) == np.array([220, 40, 40], np.uint8)).all(axis=2).sum() > 20


def test_a_game_with_no_grid_gets_its_return_chart_and_says_nothing(tmp_path):
    result = invoke("run", "--env", "gym", "--set", "id=CartPole-v1", "--generations", "1", "--population", "10",
                    "--evaluator", "serial", "--quiet", "--out", tmp_path / "r")
    assert result.code == 0 and result.err.strip() == ""
    assert (tmp_path / "r" / "trajectory.png").stat().st_size > 0
