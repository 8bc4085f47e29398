"""Which evaluator is fastest here: whole `gaframe run` commands, serial against processes.

Each case is run as a user runs it (a new process, the run directory written, the picture
drawn), with ``--evaluator serial``, ``--evaluator processes`` and without ``--evaluator``
(the default, ``gaframe.evaluation.default_evaluator``, which may play a few genomes to
estimate a generation), interleaved, median of ``--rounds``; the evaluator the default
recorded in ``config.toml`` is shown beside it. The cases: every built-in game on its batch
path, the platformer's reference path (slow Python episodes), and a plain-Python third-party
game, ``tests/plugins/gaframe-echo`` (pip-installed into a temporary folder), with its
millisecond generations and with episodes made slow (``length=3000``). Prints a table, then
``RESULT default_within_10pct=<cases where the default took at most 1.1 x the faster of the
two>/<cases> default_vs_best_max=<the largest default / faster ratio>``.

    .venv/bin/python benchmarks/evaluators.py [--rounds 7]
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path

GAFRAME = str(Path(sys.executable).with_name("gaframe"))
HERE = Path(__file__).resolve().parent
ECHO = HERE.parent / "tests" / "plugins" / "gaframe-echo"
CASES = {
    "vehicle default course (batch)": ["--env", "vehicle", "--seed", "3"],
    "vehicle pillars (batch)": ["--env", "vehicle", "--set", "course=pillars", "--seed", "3"],
    "maze m=5 (batch)": ["--env", "maze", "-m", "5", "--seed", "3"],
    "platformer (batch)": ["--env", "platformer", "--seed", "3"],
    "platformer gauntlet, reference path, 5 gens": ["--env", "platformer", "--set", "level=gauntlet",
                                                    "--rollout", "reference", "--generations", "5", "--seed", "5"],
    "echo, third-party Python, ms generations": ["--env", "echo", "--seed", "3", "--generations", "30"],
    "echo, length=3000, 5 gens": ["--env", "echo", "--set", "length=3000", "--set", "fixed=true",
                                  "--generations", "5", "--seed", "3"],
}


def run(args: list[str], out: Path, env: dict[str, str]) -> float:
    start = time.perf_counter()
    subprocess.run([GAFRAME, "run", *args, "--quiet", "--out", str(out)], check=True, capture_output=True, env=env)
    return time.perf_counter() - start


def with_echo(root: Path) -> dict[str, str]:
    """The environment of a process that has gaframe-echo installed (in a folder of this run only)."""
    target = root / "site-echo"
    subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--no-build-isolation",
                    "--target", str(target), str(ECHO)], check=True, capture_output=True)
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(target), *filter(None, [env.get("PYTHONPATH")])])
    return env


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=7)  # at 3, two identical commands differed by up to 14%
    parser.add_argument("--cases", default="", help="comma-separated words; only cases whose name has one")
    args = parser.parse_args()
    root = Path(tempfile.mkdtemp())
    cases = {k: v for k, v in CASES.items() if not args.cases or any(w in k for w in args.cases.split(","))}
    print(f"{'case':<46} {'serial s':>9} {'processes s':>12} {'default s':>10} {'picked':>10} {'vs best':>8}")
    good, worst = 0, 0.0
    try:
        env = with_echo(root)
        for name, case in cases.items():
            times: dict[str, list[float]] = {"serial": [], "processes": [], "default": []}
            chosen = set()
            for r in range(args.rounds):
                order = ("serial", "processes", "default")
                for evaluator in order[r % 3:] + order[:r % 3]:
                    out = root / f"{len(list(root.iterdir()))}"
                    extra = [] if evaluator == "default" else ["--evaluator", evaluator]
                    times[evaluator].append(run([*case, *extra], out, env))
                    if evaluator == "default":
                        chosen.add(tomllib.loads((out / "config.toml").read_text())["evaluator"])
                    assert json.loads((out / "result.json").read_text())["generations"] >= 1
                    shutil.rmtree(out)
            medians = {k: statistics.median(v) for k, v in times.items()}
            ratio = medians["default"] / min(medians["serial"], medians["processes"])
            good += ratio <= 1.1
            worst = max(worst, ratio)
            print(f"{name:<46} {medians['serial']:>9.2f} {medians['processes']:>12.2f} {medians['default']:>10.2f} "
                  f"{'/'.join(sorted(chosen)):>10} {ratio:>7.2f}x", flush=True)
    finally:
        shutil.rmtree(root, ignore_errors=True)
    print(f"RESULT default_within_10pct={good}/{len(cases)} default_vs_best_max={worst:.2f}")


if __name__ == "__main__":
    main()
