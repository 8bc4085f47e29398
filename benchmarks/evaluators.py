"""Which evaluator is fastest here: whole `gaframe run` commands, serial against processes.

Each case is run as a user runs it (a new process, the run directory written, the picture
drawn), with ``--evaluator serial`` and ``--evaluator processes``, interleaved, median of
``--rounds``; then without ``--evaluator``, to show which one the default picked. Prints a
table, then ``RESULT default_is_fastest=<cases where the default is the faster>/<cases>``.

    .venv/bin/python benchmarks/evaluators.py [--rounds 3]
"""

from __future__ import annotations

import argparse
import json
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path

GAFRAME = str(Path(sys.executable).with_name("gaframe"))
CASES = {
    "vehicle pillars (batch)": ["--env", "vehicle", "--set", "course=pillars", "--seed", "3"],
    "maze m=5 (batch)": ["--env", "maze", "-m", "5", "--seed", "3"],
    "platformer (batch)": ["--env", "platformer", "--seed", "3"],
    "platformer gauntlet, reference path, 5 gens": ["--env", "platformer", "--set", "level=gauntlet",
                                                    "--rollout", "reference", "--generations", "5", "--seed", "5"],
}


def run(args: list[str], out: Path) -> float:
    start = time.perf_counter()
    subprocess.run([GAFRAME, "run", *args, "--quiet", "--out", str(out)], check=True, capture_output=True)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    root = Path(tempfile.mkdtemp())
    print(f"{'case':<46} {'serial s':>9} {'processes s':>12} {'default':>10}")
    good = 0
    try:
        for name, case in CASES.items():
            times: dict[str, list[float]] = {"serial": [], "processes": []}
            for r in range(args.rounds):
                for evaluator in ("serial", "processes") if r % 2 else ("processes", "serial"):
                    out = root / f"{len(list(root.iterdir()))}"
                    times[evaluator].append(run([*case, "--evaluator", evaluator], out))
            out = root / "default"
            run(case, out)
            chosen = tomllib.loads((out / "config.toml").read_text())["evaluator"]
            assert json.loads((out / "result.json").read_text())["generations"] >= 1
            shutil.rmtree(out)
            medians = {k: statistics.median(v) for k, v in times.items()}
            good += chosen == min(medians, key=medians.get)
            print(f"{name:<46} {medians['serial']:>9.2f} {medians['processes']:>12.2f} {chosen:>10}")
    finally:
        shutil.rmtree(root, ignore_errors=True)
    print(f"RESULT default_is_fastest={good}/{len(CASES)}")


if __name__ == "__main__":
    main()
