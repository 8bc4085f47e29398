"""The platformer's rules on small hand-made levels, its levels and its fast path."""

import numpy as np
import pytest

from gaframe import Episodes, GaframeError, Problem, TableLayout, rollout
from gaframe.testing import check_environment, check_plugin
from gaframe_platformer import physics as P
from gaframe_platformer.components import Controls, GridSensors, KeptProgress, PaperProgress
from gaframe_platformer.env import PlatformerEnv, enemy_paths
from gaframe_platformer.level import BUILTIN, generate, parse

LEFT, RIGHT, JUMP, RIGHT_JUMP = range(4)
FLAT = """\
....................
....................
....................
....................
..S..............F..
####################
"""


def env_for(tmp_path, text, name="t.level"):
    path = tmp_path / name
    path.write_text(text)
    return PlatformerEnv(level=str(path))


def play(env, actions):
    env.reset()
    out = []
    for a in actions:
        out.append(env.step(a))
        if out[-1][2]:
            break
    return out


def test_a_jump_rises_55_units_and_lands_where_it_started(tmp_path):
    env = env_for(tmp_path, FLAT)
    env.reset()
    y0 = env.y
    heights = []
    for _ in range(30):
        heights.append(y0 - env.step(JUMP)[4]["y"])
    # rising 10 ticks (10 + 9 + ... + 1: gravity comes first), one at the top, falling 10
    assert heights[9] == heights[10] == 55 == max(heights)
    assert heights[20] == 0 and min(heights[:20]) > 0


def test_walking_right_on_flat_ground_reaches_the_flag_with_fitness_one(tmp_path):
    env = env_for(tmp_path, FLAT)
    steps = play(env, [RIGHT] * 200)
    info = steps[-1][4]
    assert steps[-1][2] and info["flag"] and info["progress"] == 1.0 and not info["dead"]
    episode = rollout(env, GridSensors(), np.full((4096, 1), RIGHT), Controls())
    assert PaperProgress()(Episodes.stack([episode]))[0] == 1.0


def test_a_hole_kills(tmp_path):
    env = env_for(tmp_path, FLAT.replace("####################\n", "########..##########\n"))
    info = play(env, [RIGHT] * 200)[-1][4]
    assert info["died"] == "hole" and info["dead"]
    episode = rollout(env, GridSensors(), np.full((4096, 1), RIGHT), Controls())
    batch = Episodes.stack([episode])
    assert PaperProgress()(batch)[0] == 0.001 and 0 < KeptProgress()(batch)[0] < 1


def test_a_jump_clears_a_three_tile_hole_and_a_three_block_wall(tmp_path):
    level = FLAT.replace("####################\n", "######...###########\n")
    level = level.replace("..S..............F..", "..S.........#....F..").replace(
        "....................\n....................\n....................\n....................\n..S",
        "....................\n....................\n............#.......\n............#.......\n..S", 1)
    env = env_for(tmp_path, level)
    actions = [RIGHT] * 14 + [RIGHT_JUMP] + [RIGHT] * 55 + [RIGHT_JUMP] + [RIGHT] * 100
    info = play(env, actions)[-1][4]
    assert info["flag"], info


def test_an_enemy_that_walks_into_the_character_kills(tmp_path):
    env = env_for(tmp_path, FLAT.replace("..S..............F..", "..S.......E......F.."))
    info = play(env, [LEFT] * 200)[-1][4]      # pressed against the left edge, waiting
    assert info["died"] == "enemy"


def test_enemies_turn_at_walls_and_fall_into_holes(tmp_path):
    text = FLAT.replace("..S..............F..", "..S.#...E...e....F..").replace(
        "####################\n", "###############..###\n")
    lv = parse(text, "t.level")
    xs, _, alive = enemy_paths(lv, 120)
    left_walker = xs[:, 0]
    turn = int(np.argmin(left_walker))
    assert 0 < turn < 120 and left_walker[turn] == 5 * P.TILE  # stopped by the block at column 5, then back
    assert left_walker[turn + 10] > left_walker[turn]
    assert not alive[-1, 1] and alive[-1, 0]                     # the right walker fell into the hole


@pytest.mark.parametrize("placed, bit", [
    ("wall up-left", 4), ("wall up", 3), ("wall up-right", 2), ("wall left", 1), ("wall right", 0),
    ("enemy right", 8), ("enemy left", 9), ("hole down-right", 5), ("hole down-left", 7),
])
def test_each_sensor_bit_lights_for_a_hand_placed_thing(tmp_path, placed, bit):
    rows = [list("...................."), list("...................."), list("...................."),
            list("...................."), list("..........S......F.."), list("####################")]
    kind, where = placed.split(" ")
    dr, dc = {"up-left": (-1, -1), "up": (-1, 0), "up-right": (-1, 1), "left": (0, -1), "right": (0, 1),
              "down-right": (1, 1), "down-left": (1, -1)}[where]
    r, c = 4 + dr, 10 + dc
    if kind == "wall":
        rows[r][c] = "#"
    elif kind == "enemy":
        rows[r][c] = "E"
    else:
        rows[5][c] = "."
    env = env_for(tmp_path, "\n".join("".join(x) for x in rows) + "\n")
    obs, _ = env.reset()
    assert obs == 1 << bit, f"{obs:012b}"
    assert where.split("-")[0] in GridSensors().describe(obs)


@pytest.mark.parametrize("text, message", [
    ("....\n.S.F\n####\n####\n", None),
    ("....\n...F\n####\n", "no start (S)"),
    ("....\n.S..\n####\n", "no flag pole (F)"),
    ("....\n.S.F\n#.##\n", "stands over a hole"),
    ("....\n.SSF\n####\n", "t.level:2: a second start"),
    ("....\n.S?F\n####\n", "t.level:2: unknown tile '?' in column 3"),
    ("....\n.S.F\n###\n", "t.level:3: row is 3 tiles wide; the first row is 4"),
    ("....\nFS..\n####\n", "must be right of the start"),
])
def test_level_files_load_and_bad_ones_are_refused(tmp_path, text, message):
    if message is None:
        assert env_for(tmp_path, text).level.flag == 3
        return
    with pytest.raises(GaframeError) as info:
        env_for(tmp_path, text)
    assert message in str(info.value)


def test_the_generator_is_seeded_and_harder_with_difficulty():
    assert generate(7, 3).text() == generate(7, 3).text() != generate(8, 3).text()
    def hazards(d):
        lv = [generate(s, d) for s in range(10)]
        return (np.mean([lv_.holes[-1].sum() for lv_ in lv]), np.mean([len(lv_.enemies) for lv_ in lv]),
                np.mean([lv_.solid[:-2].sum() for lv_ in lv]))
    easy, hard = hazards(1), hazards(5)
    assert all(h > e for e, h in zip(easy, hard))
    assert generate(0, 5).enemy_speed == 2 and generate(0, 1).enemy_speed == 1
    assert generate(0, 1).shape == (10, 80)


@pytest.mark.parametrize("name", [*BUILTIN, "generated"])
def test_fast_path_matches_the_game_tick_for_tick(name):
    env = PlatformerEnv(level=name, difficulty=4)
    layout = TableLayout(12, 2, 1)
    rng = np.random.default_rng(len(name))
    tables = layout.decode(layout.random(24, rng))
    tables[:8, :, 0] = np.where(rng.random((8, 4096)) < 0.8, RIGHT, RIGHT_JUMP)  # runners that go far
    fast = env.rollout_batch(tables, record_codes=True)
    for i, table in enumerate(tables):
        slow = rollout(env, GridSensors(), table, Controls(), record=True)
        assert fast.steps[i] == slow.steps
        assert fast.info["died"][i] == slow.info["died"] and fast.info["flag"][i] == slow.info["flag"]
        assert fast.info["progress"][i] == slow.info["progress"] and fast.info["x"][i] == slow.info["x"]
        assert np.array_equal(fast.visited[i], slow.visited)
        assert np.array_equal(fast.info["codes"][i, : slow.steps], [t["code"] for t in slow.trace[1:]])
    assert (fast.info["progress"] > 0.2).any()


def test_series_play_several_ticks_per_decision():
    env = PlatformerEnv()
    table = np.tile(np.array([RIGHT, RIGHT, RIGHT_JUMP]), (4096, 1))
    fast = env.rollout_batch(table[None])
    slow = rollout(env, GridSensors(), table, Controls())
    assert fast.steps[0] == slow.steps and slow.decisions == -(-slow.steps // 3)


def test_same_seed_same_episode():
    table = np.random.default_rng(0).integers(0, 4, size=(4096, 1))
    env = PlatformerEnv(level="generated", level_seed=3)
    a = rollout(env, GridSensors(), table, Controls(), seed=1, record=True)
    again = rollout(env, GridSensors(), table, Controls(), seed=1, record=True)  # the same env, reset
    fresh = rollout(PlatformerEnv(level="generated", level_seed=3), GridSensors(), table, Controls(), seed=1,
                    record=True)
    assert len(a.trace) > 100  # enemies move all the while, so their state must replay too
    assert a.trace == again.trace == fresh.trace and a.reward == again.reward == fresh.reward
    other = rollout(PlatformerEnv(level="generated", level_seed=4), GridSensors(), table, Controls(), seed=1,
                    record=True)
    assert other.trace != a.trace  # another level seed, another level: the comparison does see a difference


def test_components_pass_the_conformance_checks():
    check_environment(PlatformerEnv(), GridSensors(), Controls())
    check_plugin("environment", "platformer")
    check_plugin("codec", "controls")


def test_an_env_plays_one_level_and_refuses_a_list():
    with pytest.raises(GaframeError, match=r"names 2 levels; one game plays one\. The kernel splits "
                                           r"scenarios .*--set level=A,B"):
        PlatformerEnv(level="default,gaps")
    with pytest.raises(TypeError):
        PlatformerEnv(aggregate="min")  # the kernel's option now, taken out before the game is built


def test_without_a_level_the_default_one_is_the_one_scenario():
    task = Problem(env="platformer", perception="grid12", codec="controls", fitness="paper-progress",
                   series_length=1).build()
    assert task.scenarios == 1 and task.scenario_name(0) == "level default"


def test_several_levels_are_scenarios_of_one_evaluation():
    task = Problem(env="platformer", perception="grid12", codec="controls", fitness="paper-progress",
                   series_length=1, options={"env": {"level": ["generated", "gaps"], "aggregate": "min",
                                                     "level_seed": 7, "difficulty": 2}}).build()
    assert task.scenarios == 2 and task.aggregate == "min"
    assert [env.level.name for env in task.envs] == ["generated-d2-s7", "gaps"]  # generation options reach each
    assert [task.scenario_name(s) for s in range(2)] == ["level generated-d2-s7", "level gaps"]


def test_each_episode_is_drawn_on_its_own_level(tmp_path):
    import json

    from PIL import Image

    envs = [PlatformerEnv(level="default"), PlatformerEnv(level="walls")]
    table = np.full((4096, 1), RIGHT, dtype=np.int64)
    episodes = [rollout(env, GridSensors(), table, Controls(), record=True) for env in envs]
    envs[0].draw(episodes, tmp_path / "two.png", envs=envs)
    envs[1].draw(episodes[1:], tmp_path / "one.png")  # without envs: its own level
    two, one = (Image.open(tmp_path / name) for name in ("two.png", "one.png"))
    assert [title.split(":")[0] for title in json.loads(two.text["panels"])] == ["default", "walls"]
    assert [title.split(":")[0] for title in json.loads(one.text["panels"])] == ["walls"]
    assert two.size == (one.size[0], 2 * one.size[1])
    colours = {c for _, c in one.convert("RGB").getcolors(1 << 16)}
    assert (89, 89, 89) in colours and (31, 119, 180) in colours  # the level and the run are drawn