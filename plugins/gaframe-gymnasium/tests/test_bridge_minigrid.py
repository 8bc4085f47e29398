"""MiniGrid through the bridge, with the minigrid-cells perception (skipped without minigrid)."""

import json

import numpy as np
import pytest

pytest.importorskip("minigrid")

from gaframe.testing import check_environment, check_perception, invoke  # noqa: E402
from gaframe_gymnasium.bridge import GymEnv  # noqa: E402
from gaframe_gymnasium.minigrid import MinigridCells  # noqa: E402
from gaframe_gymnasium.spaces import GymActions  # noqa: E402


def test_the_cells_ahead_left_and_right():
    env = GymEnv(id="MiniGrid-Empty-5x5-v0")
    perception = MinigridCells(env)
    observation, _ = env.reset(seed=0)  # at (1, 1) facing east: the north wall on its left
    assert perception.describe(perception(observation)) == "ahead open, left blocked, right open"
    image = np.ones((7, 7, 3), dtype=np.uint8)
    image[3, 5, 0], image[2, 6, 0], image[4, 6, 0] = 8, 9, 4  # goal ahead, lava left, a door right...
    image[4, 6, 2] = 0                                        # ... that is open
    assert perception({"image": image}) == 0b10_11_00
    check_perception(perception, [observation, {"image": image}])


def test_minigrid_conforms_and_its_determinism_is_declared_right():
    env = GymEnv(id="MiniGrid-Empty-5x5-v0")
    assert env.deterministic and GymActions(env).names[7] == "turn left (code 7 = 7 % 7)"
    check_environment(env, MinigridCells(env), GymActions(env))  # deterministic: every seed the same episode
    lava = GymEnv(id="MiniGrid-LavaGapS5-v0")
    assert not lava.deterministic
    check_environment(lava, MinigridCells(lava), GymActions(lava))


def test_gaframe_run_solves_the_empty_room(tmp_path):
    out = tmp_path / "run"
    code, _, err = invoke("run", "--env", "gym", "--set", "id=MiniGrid-Empty-8x8-v0", "--perception",
                          "minigrid-cells", "--fitness", "success", "--seed", "1", "--evaluator", "serial",
                          "--out", out, "--quiet")
    assert code == 0, err
    assert json.loads((out / "result.json").read_text())["solved"]
    assert any(rule.startswith("ahead goal") for rule in json.loads((out / "elitist.json").read_text())["rules"])


def test_minigrid_cells_on_another_game_is_one_line(tmp_path):
    code, _, err = invoke("run", "--env", "gym", "--set", "id=CartPole-v1", "--perception", "minigrid-cells",
                          "--out", tmp_path / "x")
    assert code == 2 and "reads a MiniGrid agent's 7 x 7 view" in err and len(err.strip().splitlines()) == 1


def test_a_misspelled_bridge_option_reaching_an_environment_that_takes_any_is_still_named(tmp_path):
    """MiniGrid's constructors take **kwargs: the bridge cannot refuse before make, but says what was meant."""
    code, _, err = invoke("run", "--env", "gym", "--set", "id=MiniGrid-Empty-5x5-v0", "--set", "max_step=3",
                          "--out", tmp_path / "x")
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "unexpected keyword argument 'max_step'" in err and "Did you mean 'max_steps' (the bridge's option)?" in err
