"""A user's own Gymnasium environment, never registered by gaframe: ``--set id=module:Id``, as gymnasium.make takes it.

The module below is written where the test puts it on sys.path, as a user's module beside them is with
``PYTHONPATH=.``; it registers its ids with ``gymnasium.register`` when imported.
"""

import sys
import warnings

import gymnasium
import pytest

from gaframe.testing import check_plugin, invoke

MODULE = '''
import gymnasium as gym
import numpy as np
from gymnasium import spaces


class Corridor(gym.Env):
    """Walk right to cell 7 of 8."""

    metadata = {"render_modes": ["rgb_array"]}

    def __init__(self, render_mode=None):
        self.observation_space = spaces.Discrete(8)
        self.action_space = spaces.Discrete(2)
        self.render_mode = render_mode

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.x = 0
        return self.x, {}

    def step(self, action):
        self.x = max(0, min(7, self.x + (1 if action == 1 else -1)))
        return self.x, float(self.x == 7), self.x == 7, False, {}

    def render(self):
        frame = np.zeros((16, 64, 3), np.uint8)
        frame[:, self.x * 8:(self.x + 1) * 8] = 255
        return frame


class OldReset(Corridor):
    """Mistake: reset returns only the observation, as old gym did."""

    def reset(self, *, seed=None, options=None):
        return super().reset(seed=seed)[0]


class OldStep(Corridor):
    """Mistake: step returns old gym's 4-tuple."""

    def step(self, action):
        obs, reward, terminated, truncated, info = super().step(action)
        return obs, reward, terminated or truncated, info


class Crashes(Corridor):
    """Mistake: a bug in the env's own step."""

    def step(self, action):
        return self.x / 0  # line 51 of the module


class Unbounded(Corridor):
    """A Box without bounds whose second dimension never moves in random play."""

    def __init__(self, render_mode=None):
        super().__init__(render_mode)
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(2,))

    def reset(self, *, seed=None, options=None):
        x, info = super().reset(seed=seed)
        return np.array([x, 0.0], np.float32), info

    def step(self, action):
        x, reward, terminated, truncated, info = super().step(action)
        return np.array([x, 0.0], np.float32), reward, terminated, truncated, info


gym.register(id="OwnCrashes-v0", entry_point="own_gym_world:Crashes", max_episode_steps=40)
gym.register(id="OwnUnbounded-v0", entry_point="own_gym_world:Unbounded", max_episode_steps=40)
gym.register(id="OwnCorridor-v0", entry_point="own_gym_world:Corridor", max_episode_steps=40)
gym.register(id="OwnOldReset-v0", entry_point="own_gym_world:OldReset", max_episode_steps=40)
gym.register(id="OwnOldStep-v0", entry_point="own_gym_world:OldStep", max_episode_steps=40)
'''
OWN = ("--set", "fitness.high=1", "--evaluator", "serial", "--quiet")


@pytest.fixture
def own_world(tmp_path, monkeypatch):
    (tmp_path / "own_gym_world.py").write_text(MODULE)
    monkeypatch.syspath_prepend(str(tmp_path))
    yield "own_gym_world"
    sys.modules.pop("own_gym_world", None)
    for id in ("OwnCorridor-v0", "OwnOldReset-v0", "OwnOldStep-v0", "OwnCrashes-v0", "OwnUnbounded-v0"):
        gymnasium.registry.pop(id, None)


def one_line(result) -> str:
    code, _, err = result
    lines = [line for line in err.strip().splitlines() if not line.startswith("warning")]
    assert code == 2 and len(lines) == 1 and lines[0].startswith("error: ") and "Traceback" not in err, err
    return lines[0]


def test_an_id_with_its_module_is_imported_run_and_replayed(own_world, tmp_path):
    out = tmp_path / "run"
    code, _, err = invoke("run", "--env", "gym", "--set", f"id={own_world}:OwnCorridor-v0", "--set",
                          "render_mode=rgb_array", "--seed", "1", "--out", out, *OWN)
    assert code == 0, err
    assert '"solved": true' in (out / "result.json").read_text()
    assert f'id = "{own_world}:OwnCorridor-v0"' in (out / "config.toml").read_text()  # eval, replay import it again
    code, _, err = invoke("replay", out)
    assert code == 0 and (out / "replay.gif").stat().st_size > 0, err
    check_plugin("environment", "gym", id=f"{own_world}:OwnCorridor-v0", options_of={"fitness": {"high": 1}})


def test_a_run_without_rgb_array_frames_says_how_to_replay(own_world, tmp_path):
    out = tmp_path / "run"
    assert invoke("run", "--env", "gym", "--set", f"id={own_world}:OwnCorridor-v0", "--seed", "1",
                  "--out", out, *OWN).code == 0
    line = one_line(invoke("replay", out))
    assert "was made with render_mode=None" in line and "--set render_mode=rgb_array" in line
    assert not (out / "replay.gif").exists()


@pytest.mark.parametrize("id, expected", [
    ("OwnOldReset-v0", "OwnOldReset-v0's reset() returned 0 (int), not (observation, info dict)"),
    ("OwnOldStep-v0", "OwnOldStep-v0's step() does not return (observation, reward, terminated, truncated, "
                      "info), Gymnasium's API since 0.26"),
])
def test_an_old_gym_env_is_named_not_the_bridge(own_world, tmp_path, id, expected):
    line = one_line(invoke("run", "--env", "gym", "--set", f"id={own_world}:{id}", "--seed", "1",
                           "--out", tmp_path / "run", *OWN))
    assert expected in line and "bridge.py" not in line


def test_a_bug_in_the_users_env_is_placed_at_its_own_line_and_the_bridges(own_world, tmp_path):
    line = one_line(invoke("run", "--env", "gym", "--set", f"id={own_world}:OwnCrashes-v0", "--seed", "1",
                           "--out", tmp_path / "run", *OWN))
    assert "raised ZeroDivisionError: division by zero in step(" in line
    assert "(at own_gym_world.py:51, from bridge.py:" in line


def test_an_id_whose_module_cannot_be_imported_is_one_line(tmp_path):
    line = one_line(invoke("run", "--env", "gym", "--set", "id=no_such_gym_module:World-v0",
                           "--out", tmp_path / "run", *OWN))
    assert "names the module 'no_such_gym_module', which cannot be imported" in line
    assert not (tmp_path / "run").exists()


def test_a_dimension_random_play_never_moves_is_warned_about(own_world):
    """Its bounds are estimated as [0, 0]: its bit doubles the table for nothing, and cannot be recorded."""
    from gaframe_gymnasium.bridge import GymEnv
    from gaframe_gymnasium.spaces import GymAuto

    env = GymEnv(id=f"{own_world}:OwnUnbounded-v0")
    with pytest.warns(UserWarning, match=r"x1 of own_gym_world:OwnUnbounded-v0 stayed at one value in 2000 steps "
                                         r"of random play.*give it 0 bits"):
        GymAuto(env)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # its own bounds, or no bits: no warning
        GymAuto(env, bits=[2, 0])
