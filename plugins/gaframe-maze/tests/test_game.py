"""The map navigator's rules, maps and fast path."""

import itertools
import pickle

import numpy as np
import pytest

from gaframe import Episodes, GaframeError, Problem, TableLayout, rollout
from gaframe.testing import check_environment, check_plugin
from gaframe_maze.components import ItemDirection, Moves
from gaframe_maze.env import MazeEnv
from gaframe_maze.maze_map import BUILTIN, generate

# small hand-made maps are the point here; the size warning is tested in test_cli.py
pytestmark = pytest.mark.filterwarnings("ignore:.*the paper's maps are 20 x 10")

UP, RIGHT, DOWN, LEFT = range(4)
SMALL = """\
#######
#S..#.#
#.#...#
#..1.2#
#######
"""


@pytest.fixture
def small(tmp_path):
    path = tmp_path / "small.map"
    path.write_text(SMALL)
    return str(path)


def test_moves_follow_the_road_and_bump_into_walls(small):
    env = MazeEnv(map=small)
    env.reset()
    assert env.step(UP)[4]["row"] == 1           # wall above: stays
    info = env.step(RIGHT)[4]
    assert (info["row"], info["col"]) == (1, 2)
    info = env.step(DOWN)[4]                      # (2, 2) is a wall
    assert (info["row"], info["col"]) == (1, 2)


def test_stepping_on_the_item_collects_it_and_targets_the_next(small):
    env = MazeEnv(map=small)
    env.reset()
    for move in (DOWN, DOWN, RIGHT):
        obs, reward, terminated, _, info = env.step(move)
    assert reward == 0 and info["collected"] == 0
    obs, reward, terminated, _, info = env.step(RIGHT)
    assert reward == 1.0 and info["collected"] == 1 and info["interrupt"] and not terminated
    assert obs[2:] == (3, 5)                      # the next item is the target
    env.step(RIGHT)
    obs, reward, terminated, _, info = env.step(RIGHT)
    assert terminated and info["collected"] == 2


def test_an_item_not_reached_in_time_is_missed_with_partial_credit(small):
    env = MazeEnv(map=small, steps_per_item=3)
    env.reset()                                   # item 1 is 4 road moves away
    env.step(DOWN)
    env.step(DOWN)
    _, _, _, _, info = env.step(UP)
    assert info["item"] == 1 and info["collected"] == 0 and info["interrupt"]
    assert info["closeness"] == pytest.approx(2 / 4)


@pytest.mark.parametrize("cell, code, words", [
    ((3, 3), 0b0000, "here"), ((1, 3), 0b0001, "down"), ((3, 1), 0b0100, "right"),
    ((3, 5), 0b1000, "left"), ((1, 1), 0b0101, "down-right"), ((1, 5), 0b1001, "down-left"),
])
def test_perception_codes_each_direction(cell, code, words):
    perception = ItemDirection()
    assert perception((*cell, 3, 3)) == code
    assert words in perception.describe(code)
    assert perception((4, 3, 3, 3)) == 0b0010 and perception((5, 5, 3, 3)) == 0b1010  # up, up-left
    assert "never perceived" in perception.describe(0b0011)


def test_a_series_plays_in_order_and_stops_when_the_item_is_collected(small):
    env = MazeEnv(map=small)
    table = np.zeros((16, 5), dtype=np.int64)
    table[0b0101] = (DOWN, DOWN, RIGHT, RIGHT, UP)   # item 1 down-right: collected on move 4, UP is cut
    table[0b0100] = (RIGHT, RIGHT, UP, UP, UP)       # item 2 right: collected on move 2, the rest is cut
    episode = rollout(env, ItemDirection(), table, Moves(), record=True)
    cells = [(t["row"], t["col"]) for t in episode.trace[1:]]
    assert cells == [(2, 1), (3, 1), (3, 2), (3, 3), (3, 4), (3, 5)]
    assert episode.info["collected"] == 2 and episode.steps == 6 and episode.decisions == 2


@pytest.mark.parametrize("text, message", [
    ("#####\n#...#\n#####\n", "no start (S)"),
    ("#####\n#S..#\n#####\n", "no items"),
    ("#####\n#SS1#\n#####\n", "small.map:2: a second start"),
    ("#####\n#S1x#\n#####\n", "small.map:2: unknown cell 'x' in column 4"),
    ("#####\n#S1.#\n####\n", "small.map:3: row is 4 cells wide; the first row is 5"),
    ("#####\n#S13#\n#####\n", "numbered 1 to 2 with no gap, got 13"),
    ("#######\n#S.#1.#\n#######\n", "small.map:2: item 1 cannot be reached"),
])
def test_bad_map_files_are_refused_with_the_line(tmp_path, text, message):
    path = tmp_path / "small.map"
    path.write_text(text)
    with pytest.raises(GaframeError) as info:
        MazeEnv(map=str(path))
    assert message in str(info.value)


def test_the_generator_is_seeded_and_makes_valid_20_by_10_maps():
    a, b, c = generate(3), generate(3), generate(4)
    assert a.text() == b.text() and a.text() != c.text()
    assert a.shape == (10, 20) and len(a.items) == 4
    assert (a.dist[:, a.start[0], a.start[1]] > 0).all()
    assert len(generate(5, items=7).items) == 7


@pytest.mark.parametrize("name", [*BUILTIN, "generated"])
@pytest.mark.parametrize("m", [1, 3, 5])
def test_fast_path_matches_the_game_step_for_step(name, m):
    env = MazeEnv(map=name)
    layout = TableLayout(4, 2, m)
    tables = layout.decode(layout.random(40, np.random.default_rng(m)))
    fast = env.rollout_batch(tables)
    for i, table in enumerate(tables):
        slow = rollout(env, ItemDirection(), table, Moves())
        assert fast.steps[i] == slow.steps
        assert fast.info["collected"][i] == slow.info["collected"]
        assert fast.info["closeness"][i] == pytest.approx(slow.info["closeness"], abs=1e-12)
        assert (fast.info["row"][i], fast.info["col"][i]) == (slow.info["row"], slow.info["col"])
        assert np.array_equal(fast.visited[i], slow.visited)


def test_no_table_of_single_moves_collects_every_item_on_the_default_map():
    """Exhaustive: all 4**9 tables over the 9 codes that occur."""
    env = MazeEnv()
    codes = [0b0000, 0b0001, 0b0010, 0b0100, 0b0101, 0b0110, 0b1000, 0b1001, 0b1010]
    moves = np.array(list(itertools.product(range(4), repeat=9)), dtype=np.int64)
    tables = np.zeros((len(moves), 16, 1), dtype=np.int64)
    tables[:, codes, 0] = moves
    best = max(int(env.rollout_batch(chunk).info["collected"].max()) for chunk in np.array_split(tables, 16))
    assert best < len(env.map.items)


def test_same_seed_same_episode():
    table = np.random.default_rng(1).integers(0, 4, size=(16, 4))
    env = MazeEnv(map="generated", map_seed=5)
    a = rollout(env, ItemDirection(), table, Moves(), seed=1, record=True)
    again = rollout(env, ItemDirection(), table, Moves(), seed=1, record=True)  # the same env, reset
    fresh = rollout(MazeEnv(map="generated", map_seed=5), ItemDirection(), table, Moves(), seed=1, record=True)
    assert len(a.trace) > 100
    assert a.trace == again.trace == fresh.trace and a.reward == again.reward == fresh.reward
    other = rollout(MazeEnv(map="generated", map_seed=6), ItemDirection(), table, Moves(), seed=1, record=True)
    assert other.trace != a.trace  # another map seed, another map: the comparison does see a difference


def test_components_pass_the_conformance_checks():
    check_environment(MazeEnv(), ItemDirection(), Moves())
    check_plugin("environment", "maze")
    check_plugin("perception", "item-direction")
    check_plugin("codec", "moves")


def test_an_env_plays_one_map_and_refuses_a_list():
    with pytest.raises(GaframeError, match=r"names 2 maps; one game plays one\. The kernel splits "
                                           r"scenarios .*--set map=A,B"):
        MazeEnv(map="default,rooms")
    with pytest.raises(TypeError):
        MazeEnv(aggregate="min")  # the kernel's option now, taken out before the game is built


def test_without_a_map_the_default_one_is_the_one_scenario():
    task = Problem(env="maze", perception="item-direction", codec="moves", fitness="items", series_length=4).build()
    assert task.scenarios == 1 and task.scenario_name(0) == "map default"


def test_several_maps_are_scenarios_of_one_evaluation():
    task = Problem(env="maze", perception="item-direction", codec="moves", fitness="items", series_length=4,
                   options={"env": {"map": "generated, rooms", "aggregate": "min", "map_seed": 3,
                                    "items": 5}}).build()
    assert task.scenarios == 2 and task.aggregate == "min"
    assert [env.map.name for env in task.envs] == ["generated-3", "rooms"]
    assert len(task.envs[0].map.items) == 5  # the generation options reach the generated map
    assert [task.scenario_name(s) for s in range(2)] == ["map generated-3", "map rooms"]  # the game labels a generated map with its seed


def test_each_episode_is_drawn_on_its_own_map(tmp_path):
    import json

    from PIL import Image

    envs = [MazeEnv(map="default"), MazeEnv(map="spiral")]
    table = np.random.default_rng(0).integers(0, 4, size=(16, 4))
    episodes = [rollout(env, ItemDirection(), table, Moves(), record=True) for env in envs]
    envs[0].draw(episodes, tmp_path / "two.png", envs=envs)
    envs[1].draw(episodes[1:], tmp_path / "one.png")  # without envs: its own map
    two, one = (Image.open(tmp_path / name) for name in ("two.png", "one.png"))
    assert [title.split(":")[0] for title in json.loads(two.text["panels"])] == ["default", "spiral"]
    assert [title.split(":")[0] for title in json.loads(one.text["panels"])] == ["spiral"]
    assert two.size == (one.size[0], 2 * one.size[1])
    colours = {c for _, c in one.convert("RGB").getcolors(1 << 16)}
    assert (150, 150, 150) in colours and (44, 160, 44) in colours  # walls and the start are drawn

def test_the_behaviour_is_the_final_cell_and_the_share_collected():
    from gaframe import Episodes, TableLayout, rollout

    env, perception, codec = MazeEnv(), ItemDirection(), Moves()
    layout = TableLayout(perception.n, codec.k, 1)
    tables = layout.decode(layout.random(6, np.random.default_rng(2)))
    played = [rollout(env, perception, t, codec, seed=0) for t in tables]
    rows = env.behaviour(Episodes.stack(played))
    height, width = np.asarray(env.map.road).shape
    assert rows.shape == (6, 3) and len(env.behaviour_names) == 3
    for row, episode in zip(rows, played):
        info = episode.info
        assert row[0] * (height - 1) == pytest.approx(info["row"]) and row[1] * (width - 1) == pytest.approx(info["col"])
        assert row[2] == pytest.approx(info["collected"] / info["items"])
    batch = env.rollout_batch(tables, seed=0)  # the batch path's episodes describe the same behaviour
    np.testing.assert_allclose(env.behaviour(batch), rows)


def test_the_kit_fails_a_behaviour_of_the_wrong_shape():
    class Broken(MazeEnv):
        behaviour_names = ("row", "column")

        def behaviour(self, episodes):
            return np.zeros((len(episodes.steps), 3))

    with pytest.raises(AssertionError, match="behaviour_names names 2 columns, behaviour\\(episodes\\) gives 3"):
        check_environment(Broken(), ItemDirection(), Moves())

    class Ragged(MazeEnv):
        def behaviour(self, episodes):
            return np.full((2, 1), np.nan)

    with pytest.raises(AssertionError, match="must return shape"):
        check_environment(Ragged(), ItemDirection(), Moves())


def _credit_by_hand(env, table, m):
    """Each entry's share of the legs reading it that were collected, stepping the env one move at a time."""
    perceive, entries = ItemDirection(), table.shape[0]
    legs, good, leg = np.zeros(entries), np.zeros(entries), np.zeros(entries, bool)
    obs, _ = env.reset()
    ptr, terminated = 0, False
    while not terminated:
        if ptr == 0:
            code = perceive(obs)
            leg[code] = True
        obs, reward, terminated, _, info = env.step(int(table[code, ptr]))
        ptr = (ptr + 1) % m
        if info["interrupt"]:  # the leg ends: on its item (a reward) or missed
            legs += leg
            good += leg * (reward > 0)
            leg[:] = False
            ptr = 0
    with np.errstate(invalid="ignore"):
        return np.where(legs > 0, good / legs, np.nan)


def test_each_entrys_credit_is_the_share_of_its_legs_that_ended_on_the_item():
    env = MazeEnv()
    m = 5
    tables = np.random.default_rng(7).integers(0, 4, size=(60, 16, m))
    episodes = env.rollout_batch(tables)
    first = env.credit(episodes)  # the first call plays the batch again, counting the legs
    expected = np.stack([_credit_by_hand(MazeEnv(), t, m) for t in tables])
    np.testing.assert_array_equal(first, expected)
    np.testing.assert_array_equal(np.isnan(first), ~episodes.visited)  # unknown exactly where never read
    assert np.nanmin(first) == 0.0 and np.nanmax(first) == 1.0 and ((first > 0) & (first < 1)).any()
    again = env.rollout_batch(tables)  # from now on counted as it plays: the same credit, the same episodes
    np.testing.assert_array_equal(env.credit(again), first)
    np.testing.assert_array_equal(again.info["collected"], episodes.info["collected"])
    assert env.credit(episodes) is None  # not the batch it played last: the kernel's credit
    reference = Episodes.stack([rollout(env, ItemDirection(), t, Moves()) for t in tables[:3]])
    assert env.credit(reference) is None
    copy = pickle.loads(pickle.dumps(env))  # as a worker gets it: counting, without the last batch
    np.testing.assert_array_equal(copy.credit(copy.rollout_batch(tables)), first)
