"""The compiled training path plays exactly the pymunk game: same codes, crash step, progress.

From the course's start and from jittered starts (each reset seed its own), with the paper's
five sensors and with ``range5x2`` (each sensor at two ranges).
"""

import numpy as np
import pytest

from gaframe import TableLayout, rollout
from gaframe_vehicle.components import RangeSensors, Steering, TwoRangeSensors
from gaframe_vehicle.course import BUILTIN
from gaframe_vehicle.env import VehicleEnv

LAYOUT = TableLayout(5, 2, 1)


def tables_for_test(seed: int, count: int) -> np.ndarray:
    """Random tables plus a few biased to turn away from walls, so some episodes go far."""
    rng = np.random.default_rng(seed)
    tables = LAYOUT.decode(LAYOUT.random(count, rng))
    codes = np.arange(32)
    left_heavy = (codes >> 3) & 0b11  # walls on the left: turn right, and vice versa
    steer = np.where(left_heavy > (codes & 0b11), 2, np.where(left_heavy < (codes & 0b11), 1, 0))
    tables[: count // 4, :, 0] = steer
    return tables


JITTER = {"start_jitter": 1.5, "heading_jitter": 40}


@pytest.mark.parametrize("course", BUILTIN)
@pytest.mark.parametrize("m", [1, 3])
@pytest.mark.parametrize("jitter, seed", [({}, None), (JITTER, 3), (JITTER, 12345)])
def test_fast_path_matches_pymunk_step_for_step(course, m, jitter, seed):
    env = VehicleEnv(course=course, **jitter)
    perception, codec = RangeSensors(), Steering()
    tables = tables_for_test(seed=len(course) * 10 + m, count=24)
    if m > 1:  # steer, then go straight; the random three-quarters get random series
        series = np.zeros((24, 32, m), dtype=np.int64)
        series[:, :, 0] = tables[:, :, 0]
        series[6:] = np.random.default_rng(m).integers(0, 4, size=(18, 32, m))
        tables = series
    fast = env.rollout_batch(tables, seed=seed, record_codes=True)
    for i, table in enumerate(tables):
        slow = rollout(env, perception, table, codec, seed=seed, record=True)
        assert fast.steps[i] == slow.steps, f"table {i}: crash/stop step differs"
        assert fast.info["progress"][i] == slow.info["progress"]
        assert fast.info["crashed"][i] == slow.info["crashed"]
        assert fast.info["finished"][i] == slow.info["finished"]
        assert np.array_equal(fast.visited[i], slow.visited)
        assert np.array_equal(fast.info["codes"][i, : slow.steps], [t["code"] for t in slow.trace[1:]])
        assert (fast.info["x"][i], fast.info["y"][i]) == (slow.info["x"], slow.info["y"])
        assert fast.info["heading"][i] == slow.info["heading"]
    assert fast.info["crashed"].any() and (fast.info["progress"] >= (4 if m == 1 else 2)).any()


def two_range_tables(seed: int, count: int) -> np.ndarray:
    """Turn away from whichever side sees a wall nearer (near bits weigh more), else random."""
    rng = np.random.default_rng(seed)
    tables = rng.integers(0, 4, size=(count, 1024, 1))
    codes = np.arange(1024)
    pair = lambda i: (codes >> 2 * (4 - i)) & 0b11  # noqa: E731 - sensor i's (far, near) bits
    left, right = pair(0) + pair(1), pair(3) + pair(4)
    steer = np.where(left > right, 2, np.where(left < right, 1, 0))
    tables[: count // 2, :, 0] = steer
    return tables


@pytest.mark.parametrize("course", BUILTIN)
@pytest.mark.parametrize("jitter, seed", [({}, None), (JITTER, 7)])
def test_two_ranges_on_the_fast_path_match_pymunk_step_for_step(course, jitter, seed):
    env = VehicleEnv(course=course, **jitter)
    perception, codec = TwoRangeSensors(), Steering()
    tables = two_range_tables(seed=BUILTIN.index(course), count=16)
    fast = env.rollout_batch(tables, seed=seed, record_codes=True)
    seen = set()
    for i, table in enumerate(tables):
        slow = rollout(env, perception, table, codec, seed=seed, record=True)
        codes = [t["code"] for t in slow.trace[1:]]
        assert fast.steps[i] == slow.steps, f"table {i}: crash/stop step differs"
        assert fast.info["progress"][i] == slow.info["progress"]
        assert np.array_equal(fast.visited[i], slow.visited)
        assert np.array_equal(fast.info["codes"][i, : slow.steps], codes)
        seen.update(codes)
    pairs = {(c >> 2 * (4 - s)) & 0b11 for c in seen for s in range(5)}
    assert pairs == {0b00, 0b10, 0b11}  # clear, far only, near (and far): never near without far
    assert (fast.info["progress"] >= 4).any()
