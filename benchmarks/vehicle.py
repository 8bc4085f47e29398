"""Vehicle-steps per second: the training path against a plain per-vehicle pymunk loop.

Both play the same 100 tables (random, plus a quarter that steer away from
walls so that episodes run long) on every built-in course, in one process,
interleaved, median of 5 rounds each. The peer is gaframe's own generic
rollout over the pymunk environment: one vehicle at a time, five
``segment_query_first`` and one ``Space.step`` per step. Prints a table and,
last, ``RESULT vehicle_speedup=<training path / pymunk loop>``.

    .venv/bin/python benchmarks/vehicle.py [--rounds 5]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from gaframe import TableLayout, rollout
from gaframe_vehicle.components import RangeSensors, Steering
from gaframe_vehicle.course import BUILTIN
from gaframe_vehicle.env import VehicleEnv


def population(seed: int = 0, size: int = 100) -> np.ndarray:
    layout = TableLayout(5, 2, 1)
    tables = layout.decode(layout.random(size, np.random.default_rng(seed)))
    codes = np.arange(32)
    left, right = (codes >> 3) & 0b11, codes & 0b11
    tables[: size // 4, :, 0] = np.where(left > right, 2, np.where(left < right, 1, 0))
    return tables


def fast(env: VehicleEnv, tables: np.ndarray) -> int:
    return int(env.rollout_batch(tables).steps.sum())


def pymunk_loop(env: VehicleEnv, tables: np.ndarray) -> int:
    perception, codec = RangeSensors(), Steering()
    return sum(rollout(env, perception, t, codec).steps for t in tables)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    tables = population()
    fast(VehicleEnv(), tables[:2])  # compile (or load the cached kernel) outside the timing
    rates: dict[str, dict[str, list[float]]] = {c: {"fast": [], "pymunk": []} for c in BUILTIN}
    for _ in range(args.rounds):
        for course in BUILTIN:
            env = VehicleEnv(course=course)
            for name, play in (("fast", fast), ("pymunk", pymunk_loop)):
                start = time.perf_counter()
                steps = play(env, tables)
                rates[course][name].append(steps / (time.perf_counter() - start))
    print(f"{'course':<10} {'training path':>16} {'pymunk loop':>14} {'speedup':>8}   (vehicle-steps/s, median of {args.rounds})")
    speedups = []
    for course in BUILTIN:
        f, p = statistics.median(rates[course]["fast"]), statistics.median(rates[course]["pymunk"])
        speedups.append(f / p)
        print(f"{course:<10} {f:>16,.0f} {p:>14,.0f} {f / p:>7.1f}x")
    print(f"RESULT vehicle_speedup={statistics.median(speedups):.1f}")


if __name__ == "__main__":
    main()
