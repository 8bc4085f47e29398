"""`gaframe sweep --jobs J`: runs per second with J worker processes against one, side by side.

20 seeds of the pillars course (``--set course=pillars``), the paper's parameters, each
run with the serial evaluator inside its worker and writing its whole run directory
(config, checkpoints, history, result, elitist, trajectory.png). In one process, after a
warm-up sweep, rounds alternate jobs=1 and jobs=J; each round is a fresh sweep directory,
timed from the call to ``gaframe.sweep.sweep`` to its summary.csv. Printed: the median
runs/second of each and the ratio (the goal is at least 0.8 x J), and the CPU the
sweep got (CPU seconds of the process and its workers per wall second): on a machine
whose cores others use too, "cores used" says how much of the ratio the machine allowed. Every round's runs are
checked to be identical (elitist.json and the history without its seconds) whatever J.

``--cold`` also times the whole command, ``gaframe sweep ... --jobs J``, each in a fresh
process (imports, numba's cached kernels and all), which is what a user waits for.

    .venv/bin/python benchmarks/sweep_jobs.py            # jobs 1 against jobs 2, 3 rounds
    .venv/bin/python benchmarks/sweep_jobs.py --jobs 2 --rounds 5 --cold
"""

from __future__ import annotations

import argparse
import csv
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from gaframe.runtime.config import RunConfig
from gaframe.tools.sweep import sweep

SEEDS = 20


def fingerprint(out: Path) -> list[tuple[str, list[dict[str, str]]]]:
    found = []
    for run in sorted(out.glob("base/seed-*")):
        with open(run / "history.csv", newline="", encoding="utf-8") as fh:
            history = [{k: v for k, v in row.items() if k != "seconds"} for row in csv.DictReader(fh)]
        found.append(((run / "elitist.json").read_text(), history))
    return found


def cpu() -> float:
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system  # workers count once they are joined


def timed(base: RunConfig, out: Path, jobs: int, cores: list[float]) -> float:
    start, used = time.perf_counter(), cpu()
    sweep(base, [], list(range(SEEDS)), out, jobs)
    wall = time.perf_counter() - start
    cores.append((cpu() - used) / wall)
    return SEEDS / wall


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--cold", action="store_true", help="also time whole commands in fresh processes")
    args = parser.parse_args()
    base = RunConfig(env="vehicle", evaluator="serial").with_options({"env": {"course": "pillars"}})
    scratch = Path(tempfile.mkdtemp(prefix="sweep-jobs-"))
    try:
        sweep(base, [], list(range(4)), scratch / "warm", 1)
        rates: dict[int, list[float]] = {1: [], args.jobs: []}
        cores: dict[int, list[float]] = {1: [], args.jobs: []}
        reference = None
        for r in range(args.rounds):
            for jobs in (1, args.jobs):
                out = scratch / f"round-{r}-jobs-{jobs}"
                rates[jobs].append(timed(base, out, jobs, cores[jobs]))
                runs = fingerprint(out)
                assert len(runs) == SEEDS
                if reference is None:
                    reference = runs
                assert runs == reference, f"jobs={jobs} gave other runs"
        one, many = statistics.median(rates[1]), statistics.median(rates[args.jobs])
        print(f"pillars, {SEEDS} seeds, one process, median of {args.rounds} rounds (runs identical: yes)")
        print(f"{'jobs':>6} {'runs/s':>9} {'cores used':>11}  rounds (runs/s)")
        for jobs, values in rates.items():
            print(f"{jobs:>6} {statistics.median(values):>9.2f} {statistics.median(cores[jobs]):>11.2f}  "
                  f"{', '.join(f'{v:.2f}' for v in values)}")
        print(f"ratio  {many / one:.2f}x  (goal >= {0.8 * args.jobs:.1f}x)")
        if args.cold:
            gaframe = str(Path(sys.executable).with_name("gaframe"))
            print(f"\nwhole commands, fresh processes: gaframe sweep --env vehicle --seeds {SEEDS} "
                  f"--set course=pillars --jobs J")
            cold: dict[int, list[float]] = {1: [], args.jobs: []}
            for r in range(args.rounds):
                for jobs in (1, args.jobs):
                    out = scratch / f"cold-{r}-jobs-{jobs}"
                    start = time.perf_counter()
                    subprocess.run([gaframe, "sweep", "--env", "vehicle", "--seeds", str(SEEDS), "--set",
                                    "course=pillars", "--jobs", str(jobs), "--out", str(out)],
                                   check=True, stdout=subprocess.DEVNULL)
                    cold[jobs].append(time.perf_counter() - start)
            for jobs, values in cold.items():
                print(f"{jobs:>6} {statistics.median(values):>7.2f} s  {SEEDS / statistics.median(values):.2f} runs/s")
            print(f"ratio  {statistics.median(cold[1]) / statistics.median(cold[args.jobs]):.2f}x")
        print(f"RESULT sweep_jobs_ratio={many / one:.2f}")
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


if __name__ == "__main__":
    main()
