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
        for column in ("last_reward", "remaining", "start_remaining"):
            assert np.array_equal(batch.info[column], reference.info[column]), (seed, column)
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


def test_the_way_left_to_the_goal_counts_the_key_and_the_door():
    """DoorKey-5x5 seed 1: the agent at (1, 2), the key below it, the locked door to its right, the goal at
    (3, 3): take the key (1), open the door and step in (2), two moves (2) = 5; with the key in hand the
    plan is 4; LavaGapS5 seed 1 goes round the lava through the gap (4)."""
    from gaframe_gymnasium.minigrid import remaining

    door = GymEnv(id="MiniGrid-DoorKey-5x5-v0")
    _, info = door.reset(seed=1)
    assert info["remaining"] == info["start_remaining"] == 5.0
    door.step(3)  # facing down at the key: pick it up
    assert door.unwrapped.carrying is not None and remaining(door.unwrapped) == 4.0
    lava = GymEnv(id="MiniGrid-LavaGapS5-v0")
    assert lava.reset(seed=1)[1]["remaining"] == 4.0


def test_minigrid_progress_scores_the_goal_the_way_covered_and_lava():
    from gaframe.contract.episodes import Episodes
    from gaframe_gymnasium.fitness import MinigridProgress

    env = GymEnv(id="MiniGrid-LavaGapS5-v0")
    fitness = MinigridProgress(env)
    episodes = Episodes(steps=np.array([5, 100, 3, 100]), reward=np.array([0.95, 0, 0, 0]),
                        terminated=np.array([True, False, True, False]),
                        truncated=np.array([False, True, False, True]),
                        info={"last_reward": np.array([0.95, 0, 0, 0]), "remaining": np.array([0, 1, 1, np.inf]),
                              "start_remaining": np.array([4, 4, 4, 4.0])},
                        visited=np.zeros((4, 256), dtype=bool))
    assert fitness(episodes).tolist() == [1.0, 0.375, 0.0, 0.0]  # goal, 3 of 4 moves made, lava, no way left
    for bad, message in ((GymEnv(id="CartPole-v1"), "is not a MiniGrid environment"), (env, "weight must be")):
        with pytest.raises(Exception, match=message):
            MinigridProgress(bad, **({"weight": 1.5} if bad is env else {}))
