"""The Gymnasium bridge: CartPole's lockstep vector path against one environment at a time.

Both paths play the same tables with the same seed, in one process, interleaved, median of
``--rounds`` rounds: the batch path (``rollout_batch`` through ``gymnasium.make_vec``'s
CartPoleVectorEnv, the population in lockstep) and the reference path (``gaframe.rollout``
on ``gymnasium.make("CartPole-v1")``, one table after the other). Populations: random
tables (short episodes), a mix where a quarter of the tables mostly balance the pole, and
a late generation where all do (long episodes), at 10, 25, 50 and 100 tables. Each round checks that both give the same episodes.
Last line: ``RESULT gym_vector_speedup=<speedup on 100 mixed tables>``.

``--random-share`` instead measures, for the setups of docs/gymnasium.md, the share of
random tables that already solve it: 10 evaluation seeds x 100 random tables each, as
the kernel evaluates a first generation (fitness 1.0 counts as solved). ``--summarize
SWEEP_DIR`` prints a sweep's table with the median validation fitness, which the sweep's
summary.csv does not hold, read from every run's result.json.

    .venv/bin/python benchmarks/gym_bridge.py [--rounds 5]
    .venv/bin/python benchmarks/gym_bridge.py --random-share
    .venv/bin/python benchmarks/gym_bridge.py --summarize sweeps/gym-taxi   # with validation fitness
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time


import numpy as np

from gaframe import Episodes, Problem, TableLayout, rollout
from gaframe.testing import check_same_episodes
from gaframe_gymnasium.bridge import GymEnv
from gaframe_gymnasium.spaces import GymActions, GymAuto


def populations(size: int, seed: int = 0) -> dict[str, np.ndarray]:
    layout = TableLayout(4, 1, 1)
    rng = np.random.default_rng(seed)
    random = layout.decode(layout.random(size, rng))
    mixed = random.copy()
    # a quarter mostly push right only while the pole leans and turns right (code bits: angle 1,
    # angular velocity 0): episodes of a few hundred steps
    codes = np.arange(16)
    balance = ((codes >> 1) & 1) & (codes & 1)
    mixed[: max(size // 4, 1), :, 0] = np.where(rng.random((max(size // 4, 1), 16)) < 0.9, balance, 1 - balance)
    # a late generation: every table a variant of the balancing one
    late = np.where(rng.random((size, 16)) < 0.9, balance, 1 - balance)[:, :, None]
    return {"random": random, "mixed": mixed, "late": late}


def speed(rounds: int) -> None:
    env = GymEnv(id="CartPole-v1", vector="on")  # lockstep at every size (auto plays < 50 one at a time)
    perception, codec = GymAuto(env), GymActions(env)
    assert env.supports_batch(perception, codec)
    rows = []
    for size in (10, 25, 50, 100):
        for kind, tables in populations(size).items():
            fast, slow, steps = [], [], 0
            env.rollout_batch(tables, seed=0)  # build the vector env outside the timing
            for r in range(rounds):
                start = time.perf_counter()
                batch = env.rollout_batch(tables, seed=r)
                fast.append(time.perf_counter() - start)
                start = time.perf_counter()
                reference = Episodes.stack([rollout(env, perception, t, codec, seed=r) for t in tables])
                slow.append(time.perf_counter() - start)
                check_same_episodes(batch, reference)
                steps += int(batch.steps.sum())
            f, s = statistics.median(fast), statistics.median(slow)
            rows.append((size, kind, steps / rounds / size, f * 1000, s * 1000, s / f))
    print(f"{'tables':>6} {'population':<10} {'mean steps':>10} {'lockstep ms':>12} {'one at a time ms':>17} "
          f"{'speedup':>8}")
    for size, kind, mean, f, s, ratio in rows:
        print(f"{size:>6} {kind:<10} {mean:>10.1f} {f:>12.2f} {s:>17.2f} {ratio:>7.1f}x")
    print(f"RESULT gym_vector_speedup={rows[-2][-1]:.1f}")


SETUPS = [  # label, env options, perception, fitness, episodes
    ("FrozenLake-v1, is_slippery=false", {"id": "FrozenLake-v1", "is_slippery": False}, "gym-auto", "normalized-return", 1),
    ("FrozenLake-v1 (slippery), 10 episodes", {"id": "FrozenLake-v1"}, "gym-auto", "normalized-return", 10),
    ("CliffWalking-v1", {"id": "CliffWalking-v1"}, "gym-auto", "normalized-return", 1),
    ("Taxi-v4", {"id": "Taxi-v4"}, "gym-auto", "normalized-return", 1),
    ("CartPole-v1", {"id": "CartPole-v1"}, "gym-auto", "normalized-return", 1),
    ("CartPole-v1, 10 episodes", {"id": "CartPole-v1"}, "gym-auto", "normalized-return", 10),
    ("CartPole-v1, 10 episodes, bits=2", {"id": "CartPole-v1"}, ("gym-auto", {"bits": 2}), "normalized-return", 10),
    ("MountainCar-v0", {"id": "MountainCar-v0"}, "gym-auto", "normalized-return", 1),
    ("MountainCar-v0, bits=2", {"id": "MountainCar-v0"}, ("gym-auto", {"bits": 2}), "normalized-return", 1),
    ("MiniGrid-Empty-8x8-v0, success", {"id": "MiniGrid-Empty-8x8-v0"}, "minigrid-cells", "success", 1),
    ("MiniGrid-LavaGapS5-v0, success", {"id": "MiniGrid-LavaGapS5-v0"}, "minigrid-cells", "success", 1),
]


def random_share(seeds: int = 10, tables: int = 100) -> None:
    print(f"{'setup':<44} {'random tables solving':>22} {'mean fitness':>13}")
    for label, options, perception, fitness, episodes in SETUPS:
        if options["id"].startswith("MiniGrid"):
            try:
                import minigrid  # noqa: F401
            except ImportError:
                print(f"{label:<44} (minigrid is not installed)")
                continue
        perception, perception_options = perception if isinstance(perception, tuple) else (perception, {})
        task = Problem(env="gym", perception=perception, codec="gym-actions", fitness=fitness, series_length=1,
                       options={"env": options, "perception": perception_options}, episodes=episodes).build()
        values = []
        for seed in range(seeds):
            genomes = task.layout.random(tables, np.random.default_rng(seed))
            values.append(task.evaluate(genomes, seed))
        values = np.concatenate(values)
        solved = int((values >= 1.0).sum())
        print(f"{label:<44} {solved:>8} / {len(values)} ({100 * solved / len(values):4.1f}%) {values.mean():>12.3f}")


def summarize(directory: str) -> None:
    """A sweep's table with what summary.csv leaves out: the validation fitness from each result.json."""
    import json
    from pathlib import Path

    print("| setting | solved | median generations | median best fitness | median validation fitness | "
          "median seconds |")
    print("| --- | --- | --- | --- | --- | --- |")
    for setting in sorted(p for p in Path(directory).iterdir() if p.is_dir()):
        results = [json.loads(f.read_text()) for f in sorted(setting.glob("seed-*/result.json"))]
        if not results:
            continue
        solved = [r for r in results if r["solved"]]
        validation = [r["validation_fitness"] for r in results if r["validation_fitness"] is not None]
        median = statistics.median
        print(f"| {setting.name} | {len(solved)}/{len(results)} | "
              f"{median(r['generation_solved'] for r in solved) if solved else '-'} | "
              f"{median(r['best_fitness'] for r in results):.3f} | "
              f"{f'{median(validation):.3f}' if validation else '- (deterministic)'} | "
              f"{median(r['wall_seconds'] for r in results):.1f} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--random-share", action="store_true", help="the share of random tables that solve each setup")
    parser.add_argument("--summarize", metavar="SWEEP_DIR", help="a sweep's table, validation fitness included")
    args = parser.parse_args()
    if args.summarize:
        summarize(args.summarize)
    elif args.random_share:
        random_share()
    else:
        speed(args.rounds)


if __name__ == "__main__":
    main()
