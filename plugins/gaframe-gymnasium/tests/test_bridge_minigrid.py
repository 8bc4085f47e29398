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


@pytest.mark.parametrize("env_id, options", [
    ("MiniGrid-LavaGapS5-v0", {"direction": True}),
    ("MiniGrid-DoorKey-5x5-v0", {"objects": True, "carrying": True}),
    ("MiniGrid-Empty-Random-6x6-v0", {}),
])
def test_the_tree_batch_path_plays_the_reference_paths_episodes(env_id, options):
    """Random tables, several seeds: rollout_batch (tables walking the episode trees, loops cut at once)
    gives the very episodes that rollout plays one step at a time, and reuses what it played before."""
    from gaframe import rollout
    from gaframe.contract.episodes import Episodes

    env = GymEnv(id=env_id)
    perception, codec = MinigridCells(env, **options), GymActions(env)
    assert env.supports_batch(perception, codec)
    rng = np.random.default_rng(3)
    parents = rng.integers(0, 8, size=(10, 2 ** perception.n, 1))
    children = parents[rng.integers(0, 10, size=60)]  # like a GA's: sharing the way, parting somewhere on it
    for child in children:
        child[rng.integers(0, 2 ** perception.n, size=3), 0] = rng.integers(0, 8, size=3)
    tables = np.concatenate([parents, children, parents])  # the parents again: played from the trees alone
    for seed in (0, 1, 2, 7):
        batch = env.rollout_batch(tables, seed=seed)
        reference = Episodes.stack([rollout(env, perception, t, codec, seed=seed) for t in tables])
        for column in ("steps", "reward", "terminated", "truncated", "visited"):
            assert np.array_equal(getattr(batch, column), getattr(reference, column)), (seed, column)
        assert np.array_equal(batch.info["last_reward"], reference.info["last_reward"]), seed
    played = env._trees.steps
    env.rollout_batch(tables, seed=0)
    assert env._trees.steps == played  # a start it has seen: no step of the environment


def test_the_options_of_minigrid_cells_and_their_words():
    env = GymEnv(id="MiniGrid-DoorKey-5x5-v0")
    full = MinigridCells(env, objects=True, carrying=True, direction=True)
    assert full.n == 12 and MinigridCells(env).n == 6
    image = np.ones((7, 7, 3), dtype=np.uint8)
    image[3, 5, 0], image[2, 6, 0], image[4, 6, 0] = 4, 5, 2   # a door ahead (closed: state 1), a key left, a wall
    image[3, 5, 2] = 1
    image[3, 6, 0] = 5                                         # the agent holds a key
    code = full({"image": image, "direction": 3})
    assert code == 0b011_010_001_1_11
    assert full.describe(code) == "ahead door, left key, right wall, carrying, facing north"
    assert MinigridCells(env).describe(MinigridCells(env)({"image": image, "direction": 3})) == \
        "ahead blocked, left blocked, right blocked"
    with pytest.raises(Exception, match="objects must be true or false"):
        MinigridCells(env, objects="yes")
