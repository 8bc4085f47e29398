"""Large populations: time per table, peak memory and checkpoint seconds at 1,000 to 100,000 tables.

Each row is one run in a fresh process (so its peak resident memory is its own): the platformer's
``gauntlet`` level (8192-bit tables) or the maze with m = 5, the serial evaluator, ``--generations
3``, the population given, a run directory in a temporary folder. Per row:

- microseconds per table per generation: the median of generations 2 and 3 (the first pays the
  start: numba's cache, the first allocations), from ``history.csv``'s cumulative seconds; every run
  plays its 3 generations (the search's target is set above any fitness: random tables solve the
  gauntlet at 1,000);
- peak resident memory of the process (``ru_maxrss``), the embedded evaluator included;
- checkpoint seconds: one more synchronous write of the last generation's checkpoint (what the
  run writes in the background once a second), and its size.

Prints a markdown table, then ``RESULT scale_per_table_ratio_<game>=<us at the largest population /
us at the smallest>`` (issue 24's goal: within 1.5x) and ``RESULT scale_peak_mb_<game>=<MB at the
largest>`` (the goal at 100,000 on the gauntlet: at most 2,048).

    .venv/bin/python benchmarks/scale.py [--populations 1000,10000,100000] [--games gauntlet,maze]

``--where`` runs the last population of the first game once more under memray (the bench extra) and prints
where the peak goes: the allocations alive at the process's high-water mark, the largest first, each with
the lines that made it (all threads together: the background checkpoint's included).

    .venv/bin/python benchmarks/scale.py --populations 100000 --games gauntlet --where
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

GAMES = {"gauntlet": {"env": "platformer", "options": {"env": {"level": "gauntlet"}}},
         "maze": {"env": "maze", "series_length": 5}}

CHILD = r"""
import json, resource, sys, time
from pathlib import Path
from gaframe.runtime.config import RunConfig
from gaframe.runtime.run import Run

mapping, out = json.loads(sys.argv[1]), Path(sys.argv[2])
run = Run(RunConfig.from_mapping(mapping, where="benchmark"), out=out)
# benchmark only: a target above any fitness, so a run plays its 3 generations even where random tables
# solve the game (the gauntlet at 1,000 tables); the configuration itself refuses a target above 1
object.__setattr__(run.search.config, "target", 1.5)
run.execute()
seconds = [row["seconds"] for row in run.search.history]
start = time.perf_counter()
run.recorder.take(run.search.snapshot(), run.search.history)  # synchronous: written when it returns
checkpoint = time.perf_counter() - start
size = sum(p.stat().st_size for p in out.glob("checkpoint.npz"))
print(json.dumps({"seconds": seconds, "checkpoint": checkpoint, "bytes": size,
                  "peak_kb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss}))
"""


def one(game: str, population: int, work: Path) -> dict:
    mapping = {**GAMES[game], "population": population, "generations": 3, "evaluator": "serial", "seed": 1,
               "target": 1.0}
    out = work / f"{game}-{population}"
    done = subprocess.run([sys.executable, "-c", CHILD, json.dumps(mapping), str(out)], capture_output=True,
                          text=True, check=True)
    shutil.rmtree(out, ignore_errors=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


PEAK = r"""
import sys
from memray import FileReader

records = sorted(FileReader(sys.argv[1]).get_high_watermark_allocation_records(merge_threads=True),
                 key=lambda r: -r.size)
print(f"alive at the peak: {sum(r.size for r in records) / 2**20:,.0f} MiB traced")
print("| MiB | made at (innermost first) |")
print("| --- | --- |")
for r in records[:int(sys.argv[2])]:
    frames = " <- ".join(f"{f[0]} ({f[1].rsplit('/', 1)[-1]}:{f[2]})" for f in r.stack_trace()[:3])
    print(f"| {r.size / 2**20:,.1f} | {frames} |")
"""


def where(game: str, population: int, work: Path, lines: int = 10) -> None:
    """The run of ``one`` under memray; the allocations alive at its peak."""
    mapping = {**GAMES[game], "population": population, "generations": 3, "evaluator": "serial", "seed": 1,
               "target": 1.0}
    out, capture = work / f"where-{game}-{population}", work / "memray.bin"
    subprocess.run([sys.executable, "-m", "memray", "run", "-q", "-o", str(capture), "-c", CHILD, json.dumps(mapping),
                    str(out)], check=True, capture_output=True)
    subprocess.run([sys.executable, "-c", PEAK, str(capture), str(lines)], check=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--populations", default="1000,10000,100000")
    parser.add_argument("--games", default="gauntlet,maze")
    parser.add_argument("--where", action="store_true", help="where the last row's peak goes, by memray")
    args = parser.parse_args()
    populations = [int(p) for p in args.populations.split(",")]
    work = Path(tempfile.mkdtemp(prefix="gaframe-scale-"))
    results = []
    try:
        if args.where:
            where(args.games.split(",")[0], populations[-1], work)
            return
        print("| game | population | us per table per generation | peak memory MB | checkpoint s | checkpoint MB |")
        print("| --- | --- | --- | --- | --- | --- |")
        for game in args.games.split(","):
            per_table = {}
            for population in populations:
                row = one(game, population, work)
                gens = [b - a for a, b in zip(row["seconds"], row["seconds"][1:])]
                us = 1e6 * sorted(gens)[len(gens) // 2] / population if gens else float("nan")
                per_table[population] = us
                peak = row["peak_kb"] / 1024
                results.append((game, population, us, peak))
                print(f"| {game} | {population:,} | {us:.1f} | {peak:,.0f} | {row['checkpoint']:.2f} | "
                      f"{row['bytes'] / 2**20:,.1f} |", flush=True)
            print(f"RESULT scale_per_table_ratio_{game}={per_table[populations[-1]] / per_table[populations[0]]:.2f}")
            print(f"RESULT scale_peak_mb_{game}={[p for g, n, _, p in results if g == game][-1]:.0f}")
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
