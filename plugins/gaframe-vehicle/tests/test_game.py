"""The vehicle game's rules, on hand-made courses and the built-in ones."""

import json
import math

import numpy as np
import pytest

from gaframe import GaframeError, Problem, TableLayout, rollout
from gaframe.testing import check_codec, check_environment, check_perception, check_plugin
from gaframe_vehicle.components import RangeSensors, Steering
from gaframe_vehicle.course import BUILTIN
from gaframe_vehicle.env import VehicleEnv

STRAIGHT, LEFT, RIGHT = 0, 1, -1


def sensors(env):
    obs, _ = env.reset()
    return "".join(map(str, obs))


def test_no_wall_in_range_reads_all_zeros(box):
    assert sensors(VehicleEnv(course=str(box()))) == "00000"


def test_a_wall_ahead_lights_the_middle_sensor_only(box):
    assert sensors(VehicleEnv(course=str(box("wall 1.5 -0.5 1.5 0.5")))) == "00100"


def test_a_wall_beyond_range_is_not_seen(box):
    assert sensors(VehicleEnv(course=str(box("wall 2.2 -0.5 2.2 0.5")))) == "00000"
    assert sensors(VehicleEnv(course=str(box("wall 2.2 -0.5 2.2 0.5")), sensor_range=2.5)) == "00100"


@pytest.mark.parametrize("angle, bits", [(60, "10000"), (30, "01000"), (-30, "00010"), (-60, "00001")])
def test_each_sensor_looks_at_its_angle(box, angle, bits):
    a = math.radians(angle)
    cx, cy = 1.5 * math.cos(a), 1.5 * math.sin(a)  # a short wall across that ray at distance 1.5
    nx, ny = -math.sin(a) * 0.3, math.cos(a) * 0.3
    wall = f"wall {cx - nx} {cy - ny} {cx + nx} {cy + ny}"
    assert sensors(VehicleEnv(course=str(box(wall)))) == bits


def test_touching_a_wall_ends_the_episode_at_the_right_step(box):
    env = VehicleEnv(course=str(box("wall 1.0 -1 1.0 1")))
    env.reset()
    # x after each step: 0.3, 0.6 (0.4 from the wall: touching needs < radius 0.4), 0.9
    for step in (1, 2):
        *_, terminated, truncated, info = env.step(STRAIGHT)
        assert not terminated and not info["crashed"], step
    *_, terminated, _, info = env.step(STRAIGHT)
    assert terminated and info["crashed"]


def test_turning_changes_heading_by_30_degrees(box):
    env = VehicleEnv(course=str(box()))
    env.reset()
    assert env.step(LEFT)[4]["heading"] == 30
    assert env.step(RIGHT)[4]["heading"] == 0
    assert env.step(RIGHT)[4]["heading"] == 330


LAP = """\
# an open 20 x 20 box; gates 1 and 2 across the x axis (forward: east), gate 3 across y = 3
# at x in [3, 5] (forward: south, towards gate 1)
start {x} 0 0
wall -10 -10 10 -10
wall 10 -10 10 10
wall 10 10 -10 10
wall -10 10 -10 -10
gate 1 -2 1 2
gate 2 -2 2 2
gate 3 3 5 3
"""


def drive(env, plan):
    """Play (action, steps) pairs; return each step's (info, reward), step 1 first."""
    env.reset()
    out = []
    for action, steps in plan:
        for _ in range(steps):
            _, reward, terminated, _, info = env.step(action)
            out.append((info, reward))
            if terminated:
                return out
    return out


def test_gates_count_forward_crossings_once_and_in_order(tmp_path):
    path = tmp_path / "lap.course"
    path.write_text(LAP.format(x=0))
    env = VehicleEnv(course=str(path), laps=1)
    assert env.forward.tolist() == [[4, 0], [4, 0], [0, -2]]  # east, east, south
    trace = drive(env, [
        (STRAIGHT, 4),   # x 0.3 .. 1.2: over gate 1 at step 4
        (LEFT, 12),      # a closed 12-gon from (1.2, 0): back over gate 1 at step 10, forward again at 16
        (STRAIGHT, 9),   # x 1.5 .. 3.9: over gate 2 at step 19
        (LEFT, 3),       # now heading north at x = 4.31
        (STRAIGHT, 9),   # y 1.01 .. 3.41: over gate 3 backwards (northwards) at step 36
        (LEFT, 6),       # turn round to head south at (3.19, 3.11)
        (STRAIGHT, 5),   # y 2.81 at step 44: over gate 3 forwards, the lap is done
    ])
    progress = [info["progress"] for info, _ in trace]
    assert progress == [0] * 3 + [1] * 15 + [2] * 25 + [3]
    assert [step for step, (_, reward) in enumerate(trace, 1) if reward] == [4, 19, 44]
    x = [round(info["x"], 2) for info, _ in trace]
    y = [round(info["y"], 2) for info, _ in trace]
    # the geometry the plan relies on: x[i], y[i] is the position after step i + 1
    assert (x[2], x[3]) == (0.9, 1.2) and (x[8], x[9]) == (1.2, 0.9) and (x[14], x[15]) == (0.9, 1.2)
    assert (x[17], x[18]) == (1.8, 2.1)
    assert x[35] == 4.31 and (y[34], y[35]) == (2.81, 3.11)
    assert x[43] == 3.19 and (y[42], y[43]) == (3.11, 2.81)
    assert len(trace) == 44 and trace[-1][0]["finished"] and not trace[-1][0]["crashed"]


def test_a_gate_crossed_out_of_order_does_not_count(tmp_path):
    path = tmp_path / "lap.course"
    path.write_text(LAP.format(x=1.5))  # start past gate 1: gate 2 comes first
    trace = drive(VehicleEnv(course=str(path)), [(STRAIGHT, 4)])
    assert [round(info["x"], 2) for info, _ in trace] == [1.8, 2.1, 2.4, 2.7]
    assert [info["progress"] for info, _ in trace] == [0, 0, 0, 0]
    assert not any(reward for _, reward in trace)


def test_a_circling_vehicle_earns_nothing():
    env = VehicleEnv(course="oval")
    always_left = np.ones((32, 1), dtype=np.int64)
    episode = env.rollout_batch(always_left[None])
    assert not episode.info["crashed"][0] and episode.info["progress"][0] == 0
    assert episode.truncated[0] and episode.steps[0] == env.cap


def test_a_lap_is_counted_by_a_controller_that_follows_the_corridor():
    env = VehicleEnv(course="oval", laps=1)
    codes = np.arange(32)
    left, right = (codes >> 3) & 0b11, codes & 0b11  # away from the side with more walls seen
    table = np.where(left > right, 2, np.where(left < right, 1, 0))[:, None]
    episode = rollout(env, RangeSensors(), table, Steering(), record=True)
    assert episode.info["finished"] and episode.info["progress"] == len(env.course.gates)
    progress = [t["progress"] for t in episode.trace]
    assert progress == sorted(progress) and progress[-1] == 24


def test_same_seed_same_trajectory():
    table = np.random.default_rng(2).integers(0, 4, size=(32, 1))
    env = VehicleEnv(course="pillars")
    a = rollout(env, RangeSensors(), table, Steering(), seed=1, record=True)
    again = rollout(env, RangeSensors(), table, Steering(), seed=1, record=True)  # the same env, reset
    fresh = rollout(VehicleEnv(course="pillars"), RangeSensors(), table, Steering(), seed=1, record=True)
    assert len(a.trace) > 40 and a.info["progress"] > 0  # it goes somewhere before it crashes
    assert a.trace == again.trace == fresh.trace
    assert a.reward == again.reward == fresh.reward and a.steps == again.steps == fresh.steps


@pytest.mark.parametrize("course", BUILTIN)
def test_builtin_courses_pass_the_conformance_check(course):
    env = VehicleEnv(course=course)
    check_environment(env, RangeSensors(), Steering())
    check_perception(RangeSensors(), [(1, 0, 1, 0, 0)])
    check_codec(Steering())


def test_registered_components_pass_the_conformance_check():
    check_plugin("environment", "vehicle")
    check_plugin("perception", "range5")
    check_plugin("codec", "steering")


def test_an_env_drives_one_course_and_refuses_a_list():
    with pytest.raises(GaframeError, match=r"names 2 courses; one game plays one\. The kernel splits "
                                           r"scenarios .*--set course=A,B"):
        VehicleEnv(course="oval,pillars")
    with pytest.raises(TypeError):
        VehicleEnv(aggregate="min")  # the kernel's option now, taken out before the game is built


def test_without_a_course_the_default_one_is_the_one_scenario():
    task = Problem(env="vehicle", perception="range5", codec="steering", fitness="progress", series_length=1).build()
    assert task.scenarios == 1 and task.scenario_name(0) == "course pillars"


def test_several_courses_are_scenarios_of_one_evaluation():
    task = Problem(env="vehicle", perception="range5", codec="steering", fitness="progress", series_length=1,
                   options={"env": {"course": "oval,pillars", "aggregate": "min", "laps": 1}}).build()
    assert task.scenarios == 2 and task.aggregate == "min"
    assert [env.course.name for env in task.envs] == ["oval", "pillars"]
    assert all(env.laps == 1 for env in task.envs)
    assert [task.scenario_name(s) for s in range(2)] == ["course oval", "course pillars"]


def test_each_episode_is_drawn_on_its_own_course(tmp_path):
    from PIL import Image

    envs = [VehicleEnv(course="oval"), VehicleEnv(course="pillars")]
    table = np.zeros((32, 1), dtype=np.int64)  # straight on until a wall
    episodes = [rollout(env, RangeSensors(), table, Steering(), record=True) for env in envs]
    envs[0].draw(episodes, tmp_path / "two.png", envs=envs)
    envs[1].draw(episodes[1:], tmp_path / "one.png")  # without envs: its own course
    two, one = (Image.open(tmp_path / name) for name in ("two.png", "one.png"))
    assert [title.split(":")[0] for title in json.loads(two.text["panels"])] == ["oval", "pillars"]
    assert [title.split(":")[0] for title in json.loads(one.text["panels"])] == ["pillars"]
    assert two.size == (2 * one.size[0], one.size[1])
    # the trajectory is drawn: the path's blue is in the picture, and the crash's red
    colours = {c for _, c in one.convert("RGB").getcolors(1 << 16)}
    assert (31, 119, 180) in colours and (214, 39, 40) in colours


@pytest.mark.parametrize("lines, message", [
    (("bogus 1 2",), "box.course:10: unknown record 'bogus'"),
    (("wall 1 2 3",), "box.course:10: wall takes 4 values, got 3"),
    (("wall 1 2 3 x",), "box.course:10: wall values must be numbers"),
    (("start 1 1 0",), "box.course:10: a second start"),
    (("wall -1 -0.2 1 -0.2",), "the start (0, 0) is within the vehicle's radius"),
    (("wall -12 -25 -12 0",), "the lap is not closed"),
])
def test_bad_course_files_are_refused_with_the_line(box, lines, message):
    with pytest.raises(GaframeError) as info:
        VehicleEnv(course=str(box(*lines)))
    assert message in str(info.value)


def test_a_course_needs_a_start_and_three_gates(tmp_path):
    path = tmp_path / "empty.course"
    path.write_text("wall 0 0 1 1\n")
    with pytest.raises(GaframeError, match="no start record"):
        VehicleEnv(course=str(path))
    path.write_text("start 0 0 0\nwall 5 5 6 6\ngate 1 1 1 2\n")
    with pytest.raises(GaframeError, match="1 gates; a lap needs at least 3"):
        VehicleEnv(course=str(path))


def test_an_unknown_course_lists_the_builtin_ones():
    with pytest.raises(GaframeError, match="built-in courses are oval, hairpin, chicane, pillars"):
        VehicleEnv(course="monaco")


def test_both_fitness_functions_pass_the_conformance_check_and_a_bad_one_fails():
    from gaframe.testing import check_fitness
    from gaframe_vehicle.components import PaperFitness, ShapedProgress

    env = VehicleEnv(course="chicane")
    episodes = env.rollout_batch(np.random.default_rng(0).integers(0, 4, size=(30, 32, 1)))
    check_fitness(ShapedProgress(), episodes)
    check_fitness(PaperFitness(), episodes)
    with pytest.raises(AssertionError, match=r"gave \d+\.0 for episode \d+ of 30; values must be finite numbers in \[0, 1\]"):
        check_fitness(lambda e: np.asarray(e.info["progress"], dtype=float), episodes)  # gates, not a fraction


# -- jittered starts ---------------------------------------------------------------------------

def test_without_jitter_every_reset_starts_on_the_course_start():
    env = VehicleEnv(course="pillars")
    assert env.deterministic
    for seed in (None, 0, 99):
        _, info = env.reset(seed=seed)
        assert (info["x"], info["y"], info["heading"]) == (0.0, -7.5, 0.0)


def test_a_jittered_start_is_drawn_from_the_reset_seed_within_its_bounds():
    env = VehicleEnv(course="pillars", start_jitter=1.5, heading_jitter=40)
    assert not env.deterministic
    starts = {}
    for seed in range(200):
        _, info = env.reset(seed=seed)
        starts[seed] = (info["x"], info["y"], info["heading"])
    assert VehicleEnv(course="pillars", start_jitter=1.5, heading_jitter=40).reset(seed=17)[1]["heading"] \
        == starts[17][2]  # the same seed, the same start, in a fresh env too
    assert env.reset(seed=17)[1]["y"] == starts[17][1]
    xs, ys, hs = (np.array(v) for v in zip(*starts.values()))
    assert np.all(xs == 0.0)  # sideways of a start heading east: only y moves
    assert np.all(np.abs(ys + 7.5) <= 1.5) and np.ptp(ys) > 2.5
    turn = (hs + 180) % 360 - 180
    assert np.all(np.abs(turn) <= 40) and np.ptp(turn) > 70
    assert len(set(starts.values())) == 200


def test_a_jittered_heading_turns_the_sensors_with_it(box):
    # a wall 1.5 ahead of the start, 0.6 wide: seen by the middle sensor, until the heading turns away
    env = VehicleEnv(course=str(box("wall 1.5 -0.3 1.5 0.3")), heading_jitter=90)
    seen = {}
    for seed in range(60):
        obs, info = env.reset(seed=seed)
        seen[seed] = (obs[2], info["heading"])
    turned = [(bit, (h + 180) % 360 - 180) for bit, h in seen.values()]
    assert all(bit == 1 for bit, h in turned if abs(h) < 5) and all(bit == 0 for bit, h in turned if abs(h) > 20)
    assert {bit for bit, _ in turned} == {0, 1}


@pytest.mark.parametrize("options, message", [
    ({"start_jitter": 2.7}, "start_jitter=2.7 would start the vehicle within its radius 0.4 of wall"),
    ({"start_jitter": -0.1}, "start_jitter must be a number of metres in [0, 200]"),
    ({"heading_jitter": 181}, "heading_jitter must be a number of degrees in [0, 180]"),
    ({"heading_jitter": float("nan")}, "heading_jitter must be a number"),
    ({"start_jitter": True}, "start_jitter must be a number"),
])
def test_bad_jitter_is_refused_naming_the_option(options, message):
    with pytest.raises(GaframeError, match=None) as info:
        VehicleEnv(course="pillars", **options)
    assert message in str(info.value) and str(info.value).startswith("vehicle: ")


def test_the_largest_start_jitter_the_error_names_is_allowed():
    with pytest.raises(GaframeError) as info:
        VehicleEnv(course="oval", start_jitter=10)
    most = float(str(info.value).rsplit("at most ", 1)[1].split()[0])
    VehicleEnv(course="oval", start_jitter=most * 0.99)


# -- range5x2: each sensor at two ranges -------------------------------------------------------

@pytest.mark.parametrize("distance, bits", [(0.8, 0b11), (1.5, 0b10), (2.5, 0b00)])
def test_two_ranges_tell_a_near_wall_from_a_far_one(box, distance, bits):
    from gaframe_vehicle.components import TwoRangeSensors

    env = VehicleEnv(course=str(box(f"wall {distance} -0.3 {distance} 0.3")), sensor_range=2.0)
    obs, _ = env.reset()
    code = TwoRangeSensors()(obs)
    assert code == bits << 4  # the middle sensor (third of five) only
    assert RangeSensors()(obs) == (0b00100 if bits else 0)  # the paper's perception reads the far bits


def test_two_ranges_describe_and_refuse_a_plain_tuple():
    from gaframe_vehicle.components import TwoRangeSensors

    p = TwoRangeSensors()
    assert p.describe(0b11_10_00_00_00) == "sensors 11 10 00 00 00 (left 60 near, left 30 far)"
    assert "never perceived" in p.describe(0b01_00_00_00_00)
    with pytest.raises(ValueError, match="range5x2 reads the vehicle's readings"):
        p((1, 0, 0, 0, 0))


def test_two_ranges_read_the_course_of_their_own_scenario():
    """An observation's near bits are cast where it was read, whatever its env or another did since."""
    from gaframe_vehicle.components import TwoRangeSensors

    oval, pillars = VehicleEnv(course="oval"), VehicleEnv(course="pillars", start_jitter=2, heading_jitter=30)
    obs, info = pillars.reset(seed=4)
    expected = pillars._rays(info["x"], info["y"], 0, pillars.dirs, 1.0)
    code = TwoRangeSensors()(pillars.reset(seed=4)[0])
    oval.reset()
    pillars.reset(seed=5)
    for _ in range(3):
        pillars.step(1)
    assert obs.near == expected and TwoRangeSensors()(obs) == code
    check_plugin("perception", "range5x2")
