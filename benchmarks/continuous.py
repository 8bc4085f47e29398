"""Pendulum, MountainCarContinuous and Acrobot against their usual thresholds, over 100 fresh episodes.

Each row is a command a user types (the Gymnasium bridge, one process, ``--evaluator serial``); its
elitist then plays 100 fresh episodes, seeds 10000..10099, on ``gymnasium.make(id)`` with the
environment's own time limit (through ``gaframe.load_policy``, as a user would deploy it), and the
mean return is compared with the threshold. Beside it, luck: the same command stopped after its
first generation (the best of its first random population, ``--generations 1``), played the same way.

    .venv/bin/python benchmarks/continuous.py [--only Pendulum-v1,...] [--seeds N]

Prints a markdown table (environment, action space, command, seconds, mean return, luck, threshold,
reached) for docs/gymnasium.md.
"""

from __future__ import annotations

import argparse
import shlex
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

#: (id, the arguments of its documented command after the id, the threshold on the mean return)
ROWS = [
    # Pendulum: cos, sin and the angular velocity in 4, 4 and 8 bins, finer near the top (the bounds) and
    # over the speeds that matter; three torques; the return as the fitness (high=0: no clipping), so a
    # target of -185 can be asked for, and a table that reaches it on its generation's episodes is held to
    # 100 held-out evaluations; fewer bit flips (0.005: about one a child) for 200 generations of 50 tables
    ("Pendulum-v1", ["--generations", "200", "--set", "perception.bits=[2,2,3]",
                     "--set", "perception.bounds=[[-1,1],[-0.5,0.5],[-6,6]]", "--set", "codec.bins=3",
                     "--set", "fitness.high=0", "--population", "50", "--episodes", "6", "--mutation-rate", "0.005",
                     "--target", "0.9439"], -200.0),
    ("MountainCarContinuous-v0", ["--generations", "100"], 90.0),
    ("Acrobot-v1", ["--generations", "100"], -100.0),
]
FRESH = range(10000, 10100)


def fresh_mean(run: Path, env_id: str) -> float:
    import gymnasium

    import gaframe

    policy = gaframe.load_policy(run)
    env = gymnasium.make(env_id)
    returns = []
    for seed in FRESH:
        observation, _ = env.reset(seed=seed)
        policy.reset()
        total, done = 0.0, False
        while not done:
            observation, reward, terminated, truncated, _ = env.step(policy(observation))
            total += float(reward)
            done = terminated or truncated
        returns.append(total)
    return float(np.mean(returns))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", default="")
    parser.add_argument("--seeds", type=int, default=1, help="GA seeds 1..N of each command")
    args = parser.parse_args()
    gaframe = str(Path(sys.executable).with_name("gaframe"))
    work = Path(tempfile.mkdtemp(prefix="gaframe-continuous-"))
    import gymnasium

    print("| environment | action space | command | seconds | mean return, 100 fresh episodes | best of its first random "
          "population | threshold | reached |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for env_id, extra, threshold in ROWS:
        if args.only and env_id not in args.only.split(","):
            continue
        for seed in range(1, args.seeds + 1):
            command = ["gaframe", "run", "--env", "gym", "--set", f"id={env_id}", "--evaluator", "serial",
                       "--seed", str(seed), *extra]
            start = time.perf_counter()
            subprocess.run([gaframe, *command[1:], "--quiet", "--out", str(work / f"{env_id}-{seed}")], check=True)
            seconds = time.perf_counter() - start
            learnt = fresh_mean(work / f"{env_id}-{seed}", env_id)
            lucky_command = [*command[1:], "--generations", "1", "--quiet", "--out",
                             str(work / f"{env_id}-{seed}-gen1")]
            subprocess.run([gaframe, *lucky_command], check=True)
            luck = fresh_mean(work / f"{env_id}-{seed}-gen1", env_id)
            space = gymnasium.make(env_id).action_space
            print(f"| {env_id} | `{space}` | `{shlex.join(command)}` | {seconds:.0f} | {learnt:.1f} | {luck:.1f} | "
                  f">= {threshold:g} | {'yes' if learnt >= threshold else 'no'} |", flush=True)


if __name__ == "__main__":
    main()
