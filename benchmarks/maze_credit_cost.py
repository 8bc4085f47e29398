"""What the maze's credit costs its batch path: a run whose engine does not ask for it, and one that does.

    git worktree add /tmp/base 635fd96        # the maze before MazeEnv.credit
    .venv/bin/python benchmarks/maze_credit_cost.py --base /tmp/base

plays 100 random tables (m = 5) on the default map with the base commit's ``MazeEnv`` (if ``--base`` is given),
this checkout's, and this checkout's counting the legs (as it does once an engine has asked for credit),
interleaved in one process, 15 rounds of 20 batches each, and prints each one's median milliseconds a batch.
Measured 2026-12-25: 10.092 (635fd96), 10.109 (+0.2%), counting 10.614 ms (+5%); again (13:03): 9.871,
9.873 (+0.0%), 10.499 ms (+6.4%).
"""

from __future__ import annotations

import argparse
import importlib.util
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parents[1]


def load(root: Path, name: str):
    spec = importlib.util.spec_from_file_location(name, root / "plugins/gaframe-maze/gaframe_maze/env.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--base", type=Path, help="a checkout of the commit to compare with")
    parser.add_argument("--rounds", type=int, default=15)
    args = parser.parse_args()
    tables = np.random.default_rng(0).integers(0, 4, size=(100, 16, 5))
    envs = {}
    if args.base:
        envs["base"] = load(args.base, "base_env").MazeEnv()
    here = load(HERE, "this_env")
    envs["this checkout"] = here.MazeEnv()
    envs["counting legs"] = here.MazeEnv()
    envs["counting legs"]._track = True  # what the first credit() call switches on
    seconds = {name: [] for name in envs}
    for _ in range(args.rounds):
        for name, env in envs.items():
            began = time.perf_counter()
            for _ in range(20):
                env.rollout_batch(tables)
            seconds[name].append((time.perf_counter() - began) / 20)
    first = np.median(next(iter(seconds.values())))
    for name, values in seconds.items():
        median = np.median(values)
        print(f"{name:15s} {median * 1e3:7.3f} ms a batch of 100 ({median / first - 1:+.1%})")


if __name__ == "__main__":
    main()
