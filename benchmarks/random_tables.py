"""How often a random table already solves each built-in task: the GA's baseline.

For every course, map and level of the docs' result tables, TABLES uniformly random
tables (``layout.random``, the GA's own initial population) are evaluated through the
task's own evaluation path (the game's batch path where it plays) with the paper's
fitness, and a table counts as solving when its fitness reaches the run target 1.0: the
vehicle drove its laps (``paper``), the maze character collected every item
(``collected``), the platformer reached the flag (``paper-progress``). Printed with a 95%
Wilson interval, and the chance that a first generation of 100 random tables holds a
solver (1 - (1 - p)^100), which is what "solved in generation 1" of a sweep estimates.

    .venv/bin/python benchmarks/random_tables.py               # 10,000 tables per setup
    .venv/bin/python benchmarks/random_tables.py --tables 2000 --game vehicle

The vehicle's random starts (``start_jitter``, ``heading_jitter``) are not deterministic:
there each batch of 100 tables meets its own seed, and a table solves when it drives its
laps from all 5 starts of its evaluation (``--episodes 5``, as the docs' sweeps train).
"""

from __future__ import annotations

import argparse

import numpy as np

from gaframe.runtime.config import RunConfig
from gaframe.runtime.problem import Problem
from gaframe.tools.sweep import wilson

JITTER = {"start_jitter": 1.5, "heading_jitter": 30}  # the docs' random starts
SETUPS = [  # game, label, env options, fitness, series length[, episodes per evaluation]
    *[("vehicle", f"course={c}", {"course": c}, "paper", 1) for c in ("oval", "hairpin", "chicane", "pillars")],
    *[("vehicle", f"{c}, random starts", {"course": c, **JITTER}, "paper", 1, 5) for c in ("oval", "pillars")],
    *[("maze", f"series_length={m}", {}, "collected", m) for m in (1, 2, 3, 4, 5, 6)],
    *[("platformer", f"level={lv}", {"level": lv}, "paper-progress", 1)
      for lv in ("default", "gaps", "walls", "gauntlet")],
]
BATCH = 1000


def share(game: str, options: dict, fitness: str, m: int, tables: int, seed: int = 0,
          episodes: int = 1) -> tuple[int, str]:
    config = RunConfig(env=game, fitness=fitness, series_length=m, options={"env": options}, seed=0,
                       episodes=episodes).resolved()
    task = Problem.of(config).build()
    rng = np.random.default_rng(seed)
    solved = 0
    batch = BATCH if task.deterministic else 100  # random starts: a seed (starts) for every 100 tables
    for i in range(0, tables, batch):
        genomes = task.layout.random(min(batch, tables - i), rng)
        solved += int((task.evaluate(genomes, seed + i) >= 1.0).sum())
    return solved, task.path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tables", type=int, default=10_000, help="random tables per setup")
    parser.add_argument("--game", choices=("vehicle", "maze", "platformer"), default=None)
    args = parser.parse_args()
    print(f"{'game':<11} {'setup':<22} {'path':<9} {'solving':>14} {'share':>8} {'95% interval':>18} "
          f"{'P(gen 1)':>9}")
    for game, label, options, fitness, m, *episodes in SETUPS:
        if args.game and game != args.game:
            continue
        solved, path = share(game, options, fitness, m, args.tables, episodes=episodes[0] if episodes else 1)
        p = solved / args.tables
        low, high = wilson(solved, args.tables)
        print(f"{game:<11} {label:<22} {path:<9} {solved:>6} / {args.tables:<6} {100 * p:>7.2f}% "
              f"{100 * low:>7.2f}-{100 * high:.2f}% {1 - (1 - p) ** 100:>9.3f}")


if __name__ == "__main__":
    main()
