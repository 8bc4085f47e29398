"""Platformer ticks per second: the training path, and the plain per-character Python loop.

Both play the same 100 tables on every built-in level (random tables, a
quarter of them biased to run right so episodes last), in one process,
interleaved, median of 5 rounds. The peer is the reference game played one
character at a time through gaframe's generic rollout: the rule functions of
``physics.py`` run as plain Python. Last line:
``RESULT platformer_ticks_per_s=<training path ticks per second>``.

    .venv/bin/python benchmarks/platformer.py [--rounds 5]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from gaframe import TableLayout, rollout
from gaframe_platformer.components import Controls, GridSensors
from gaframe_platformer.env import PlatformerEnv
from gaframe_platformer.level import BUILTIN


def population(seed: int = 0, size: int = 100) -> np.ndarray:
    layout = TableLayout(12, 2, 1)
    rng = np.random.default_rng(seed)
    tables = layout.decode(layout.random(size, rng))
    tables[: size // 4, :, 0] = np.where(rng.random((size // 4, 4096)) < 0.8, 1, 3)
    return tables


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--python-tables", type=int, default=20, help="tables the Python loop plays per level")
    args = parser.parse_args()
    tables = population()
    PlatformerEnv().rollout_batch(tables[:2])  # compile (or load the cached kernel) outside the timing
    fast, slow = [], []
    perception, codec = GridSensors(), Controls()
    for _ in range(args.rounds):
        for name in BUILTIN:
            env = PlatformerEnv(level=name)
            start = time.perf_counter()
            ticks = env.rollout_batch(tables).steps.sum()
            fast.append(ticks / (time.perf_counter() - start))
            start = time.perf_counter()
            ticks = sum(rollout(env, perception, t, codec).steps for t in tables[: args.python_tables])
            slow.append(ticks / (time.perf_counter() - start))
    f, s = statistics.median(fast), statistics.median(slow)
    print(f"training path      {f:>14,.0f} ticks/s")
    print(f"plain Python loop  {s:>14,.0f} ticks/s")
    print(f"ratio              {f / s:>14.0f}x")
    print(f"RESULT platformer_ticks_per_s={f:.0f}")


if __name__ == "__main__":
    main()
