"""Dask at scale: what crosses the wire, what a task costs, how a generation's time falls with workers.

    .venv/bin/python benchmarks/dask_scale.py [--generations 12] [--sleep 0.005] [--attempts 2] [--only vehicle]

Four parts, one sitting, real clusters (``LocalCluster`` processes, one thread each):

1. **Bytes per table.** What the evaluator ships per table per generation: one chunk's packed genomes
   serialized as Dask serializes them (``distributed.protocol.serialize_bytes``), divided by its tables,
   for the vehicle's table and the platformer gauntlet's 8192 bits; beside it, the same chunk unpacked
   (one byte a bit, what was shipped before) and the fitness coming back.
2. **A task's overhead.** The round trip of an empty task (median of 30, one at a time: what a chunk
   costs beyond its work) and the scheduler's time per task with 1,000 in flight (what bounds how many
   tasks a second it can hand out).
3. **One worker against two, end to end.** ``gaframe run --env vehicle --rollout reference --evaluator
   dask --set evaluator.workers=W --population 200 --set course=pillars,chicane,hairpin --set laps=5``
   (long episodes: the vehicle's pymunk physics, step by step, 5 laps on each of three courses), W = 1
   and 2 alternately, ``--attempts`` times each (2), whole-command wall seconds, and the median of the
   attempts' ratios, each attempt's 1-worker run against the 2-worker run right after it (this
   machine's speed drifts by up to 2x over minutes: a pair run back to back shares the drift); the
   histories must be identical, and identical to ``--evaluator serial``'s. ``--only vehicle`` runs
   this part alone.
4. **A slow simulator, and the model.** ``benchmarks/slowsim.py`` sleeps SLEEP seconds an episode (a
   simulator whose time does not need a core): seconds per generation with 1, 2, 4 and 8 worker
   processes (from history.csv, the generations after the second, so the cluster's start and the first
   builds are left out), against the model

       T(W) = max(N * s / W + k * o, W * k * q) + g

   with N tables a generation, s seconds a table, k chunks a worker (what the evaluator chooses), o a task's
   round trip, q the scheduler's time a task and g the rest of a generation (the engine, the kernel: the
   serial run's time a generation with sleep 0). The model then plans 8, 64 and 512 workers for 100,000
   tables of 8192 bits at 10 ms a table, adding the wire: N * b / B, b the bytes per table above and B an
   assumed 1 Gbit/s from the run's machine (an assumption, not measured here).

Prints the tables as markdown and ``RESULT`` lines: ``dask_speedup_1_to_2`` and the bytes per table.
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
GAFRAME = str(Path(sys.executable).with_name("gaframe"))
BANDWIDTH = 1e9 / 8  # bytes a second: the 1 Gbit/s the plan assumes


def _nothing() -> None:
    return None


def wire_bytes(bits: int, tables: int = 100) -> tuple[float, float, float]:
    """(packed, unpacked, fitness) bytes per table of one chunk of ``tables`` genomes of ``bits`` bits."""
    from distributed.protocol import serialize_bytes

    genomes = np.random.default_rng(0).integers(0, 2, size=(tables, bits), dtype=np.uint8)
    packed = len(serialize_bytes(np.packbits(genomes, axis=1))) / tables
    unpacked = len(serialize_bytes(genomes)) / tables
    fitness = len(serialize_bytes(np.zeros(tables))) / tables
    return packed, unpacked, fitness


def task_costs() -> tuple[float, float]:
    """(round trip of one empty task, scheduler seconds a task with 1,000 in flight) on a 2-worker cluster."""
    import logging

    from dask.distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                      silence_logs=logging.CRITICAL) as cluster, Client(cluster) as client:
        client.submit(_nothing, pure=False).result()
        trips = []
        for _ in range(30):
            start = time.perf_counter()
            client.submit(_nothing, pure=False).result()
            trips.append(time.perf_counter() - start)
        start = time.perf_counter()
        client.gather([client.submit(_nothing, pure=False) for _ in range(1000)])
        return statistics.median(trips), (time.perf_counter() - start) / 1000


def _burn(n: int) -> float:
    start = time.thread_time()
    x = 0
    for i in range(n):
        x += i
    return time.thread_time() - start


def bookkeeping(quiet: bool) -> float:
    """The embedded cluster's own CPU (scheduler, nannies, client, the workers' other threads) while its 2
    workers play 40 CPU-bound tasks, as a share of the tasks' own CPU: with gaframe-dask's ``QUIET``
    settings or Dask's defaults. On 2 cores it is taken from the work."""
    import psutil
    from dask.distributed import Client

    import gaframe_dask.evaluator as evaluator

    kept = evaluator.QUIET
    evaluator.QUIET = kept if quiet else {}
    try:
        cluster = evaluator._cluster(2)
    finally:
        evaluator.QUIET = kept
    with cluster, Client(cluster) as client:
        client.gather([client.submit(_burn, 1000, pure=False) for _ in range(4)])  # started and warm
        processes = [psutil.Process(), *psutil.Process().children(recursive=True)]
        before = [sum(p.cpu_times()[:2]) for p in processes]
        tasks = sum(client.gather([client.submit(_burn, 2_000_000, pure=False) for _ in range(40)]))
        total = sum(sum(p.cpu_times()[:2]) - b for p, b in zip(processes, before))
    return (total - tasks) / tasks


def command(args: list[str], out: Path, env: dict[str, str] | None = None) -> float:
    start = time.perf_counter()
    done = subprocess.run([GAFRAME, *args, "--out", str(out), "--quiet"], capture_output=True, text=True, env=env,
                          cwd=out.parent)
    seconds = time.perf_counter() - start
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(args)}: {done.stderr.strip()}")
    return seconds


BURN = "import time\nstart = time.perf_counter()\nx = 0\nfor i in range(12_000_000):\n    x += i\n" \
       "print(time.perf_counter() - start)"


def ceiling() -> float:
    """What this machine gives two CPU-bound processes against one, now: a pure-Python loop of fixed work
    (about a second) in one process, then in two at once; 2 x the one's seconds over the slower of the
    two's. The ceiling of any 1- against 2-worker speedup in the same minutes (this machine's second core
    is at times not there: the two then take twice as long, the ceiling falls towards 1)."""
    one = float(subprocess.run([sys.executable, "-c", BURN], capture_output=True, text=True, check=True).stdout)
    both = [subprocess.Popen([sys.executable, "-c", BURN], stdout=subprocess.PIPE, text=True) for _ in range(2)]
    return 2 * one / max(float(p.communicate()[0]) for p in both)


def history(out: Path) -> list[list[str]]:
    return [row[:5] for row in csv.reader(open(out / "history.csv"))]


def per_generation(out: Path, skip: int = 2) -> float:
    """Seconds a generation after the first ``skip`` (the cluster's start and the workers' first builds)."""
    rows = list(csv.DictReader(open(out / "history.csv")))
    return (float(rows[-1]["seconds"]) - float(rows[skip - 1]["seconds"])) / (len(rows) - skip)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--generations", type=int, default=8, help="of the vehicle's runs")
    parser.add_argument("--sleep", type=float, default=0.005, help="the slow simulator's seconds an episode")
    parser.add_argument("--attempts", type=int, default=2, help="1- and 2-worker pairs of the vehicle's runs")
    parser.add_argument("--only", choices=["vehicle"], help="the 1- against 2-worker part alone")
    args = parser.parse_args(argv)
    from gaframe import Problem
    from gaframe_dask.evaluator import chunks_for

    vehicle_bits = Problem(env="vehicle", perception="range5", codec="steering", fitness="progress",
                           series_length=1).build().layout.genome_length
    lines = ["| table | packed genomes, bytes a table | unpacked (one byte a bit) | fitness back |",
             "| --- | --- | --- | --- |"]
    wire = {}
    for name, bits in (("vehicle", vehicle_bits), ("gauntlet", 8192)):
        packed, unpacked, fitness = wire_bytes(bits)
        wire[name] = packed
        lines.append(f"| {name} ({bits} bits) | {packed:.1f} | {unpacked:.1f} | {fitness:.1f} |")
    if not args.only:
        print("\n".join(lines), "\n", flush=True)

    shares = {quiet: [bookkeeping(quiet) for _ in range(2)] for quiet in (False, True)}
    print("| the embedded cluster's own CPU, as a share of its tasks' (2 workers, 40 tasks) | Dask's defaults | "
          "gaframe-dask's QUIET |\n| --- | --- | --- |\n| two measurements | "
          f"{' / '.join(f'{x:.1%}' for x in shares[False])} | {' / '.join(f'{x:.1%}' for x in shares[True])} |\n",
          flush=True)

    trip, scheduler = task_costs()
    print(f"| a task's round trip (empty, one at a time) | the scheduler's time a task (1,000 in flight) |\n"
          f"| --- | --- |\n| {trip * 1e3:.2f} ms | {scheduler * 1e3:.3f} ms |\n", flush=True)

    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        vehicle = ["run", "--env", "vehicle", "--rollout", "reference", "--seed", "2", "--generations",
                   str(args.generations), "--population", "200", "--set", "course=pillars,chicane,hairpin",
                   "--set", "laps=5"]
        command([*vehicle, "--evaluator", "serial"], folder / "serial")
        seconds: dict[int, list[float]] = {1: [], 2: []}
        ceilings = []
        for attempt in range(args.attempts):
            before = ceiling()
            for workers in (1, 2):
                out = folder / f"dask-{workers}-{attempt}"
                seconds[workers].append(command([*vehicle, "--evaluator", "dask", "--set",
                                                 f"evaluator.workers={workers}"], out))
                if history(out) != history(folder / "serial"):
                    raise SystemExit(f"{workers} workers gave another history than serial")
            ceilings.append((before + ceiling()) / 2)  # the machine's ceiling around the pair
        one, two = statistics.median(seconds[1]), statistics.median(seconds[2])
        pairs = [a / b for a, b in zip(seconds[1], seconds[2])]
        generations = len(history(folder / "serial")) - 1
        print(f"| vehicle, --rollout reference, {generations} generations | whole command, median of "
              f"{args.attempts} |\n| --- | --- |\n"
              f"| 1 worker | {one:.2f} s ({', '.join(f'{x:.1f}' for x in seconds[1])}) |\n"
              f"| 2 workers | {two:.2f} s ({', '.join(f'{x:.1f}' for x in seconds[2])}) |\n"
              f"| speedup, the median of the pairs' | {statistics.median(pairs):.2f}x "
              f"({', '.join(f'{x:.2f}' for x in pairs)}) |\n"
              f"| the machine's ceiling around each pair (two CPU-bound processes against one) | "
              f"{statistics.median(ceilings):.2f}x ({', '.join(f'{x:.2f}' for x in ceilings)}) |\n"
              f"| the pairs' share of their ceiling, median | {statistics.median(p / c for p, c in zip(pairs, ceilings)):.0%} "
              f"|\n", flush=True)
        if args.only:
            print(f"RESULT dask_speedup_1_to_2={statistics.median(pairs):.3f}")
            print(f"RESULT machine_ceiling_1_to_2={statistics.median(ceilings):.3f}")
            return

        env = {**os.environ, "PYTHONPATH": str(ROOT / "benchmarks") + os.pathsep + os.environ.get("PYTHONPATH", ""),
               "GAFRAME_PLUGINS": "slowsim"}
        slow = ["run", "--env", "slowsim", "--seed", "1", "--generations", "8", "--population", "100",
                "--validation", "0"]
        command([*slow, "--set", "sleep=0", "--evaluator", "serial"], folder / "g", env)
        g = per_generation(folder / "g")
        n, s = 100, args.sleep
        measured = {}
        rows = ["| workers | chunks a worker | seconds a generation | model | speedup | model's speedup |",
                "| --- | --- | --- | --- | --- | --- |"]
        base = None
        for workers in (1, 2, 4, 8):
            out = folder / f"slow-{workers}"
            command([*slow, "--set", f"sleep={s}", "--evaluator", "dask", "--set", f"evaluator.workers={workers}"],
                    out, env)
            measured[workers] = per_generation(out)
            k = chunks_for(n * s / workers + trip, trip, workers, scheduler) // workers  # the evaluator's choice
            model = max(n * s / workers + k * trip, workers * k * scheduler) + g
            base = base or (measured[workers], model)
            rows.append(f"| {workers} | {k} | {measured[workers]:.3f} | {model:.3f} | "
                        f"{base[0] / measured[workers]:.2f}x | {base[1] / model:.2f}x |")
        print(f"slow simulator: {n} tables of {s * 1e3:g} ms, the rest of a generation g = {g * 1e3:.1f} ms\n")
        print("\n".join(rows), "\n", flush=True)

    n, s, b = 100_000, 0.010, wire["gauntlet"]
    one_worker = n * s + g
    plan = ["| workers | chunks a worker | seconds a generation (model) | of which the wire | speedup |",
            "| --- | --- | --- | --- | --- |"]
    for workers in (1, 8, 64, 512):
        k = chunks_for(n * s / workers + trip, trip, workers, scheduler) // workers
        t = max(n * s / workers + k * trip, workers * k * scheduler) + g + n * b / BANDWIDTH
        wire_seconds = n * b / BANDWIDTH
        plan.append(f"| {workers} | {k} | {t:.2f} | {wire_seconds:.2f} | {(one_worker + wire_seconds) / t:.1f}x |")
    print(f"plan: {n:,} tables of 8192 bits, {s * 1e3:g} ms a table, wire at {BANDWIDTH * 8 / 1e9:g} Gbit/s "
          f"(assumed)\n")
    print("\n".join(plan), "\n")
    print(f"RESULT dask_speedup_1_to_2={statistics.median(pairs):.3f}")
    print(f"RESULT machine_ceiling_1_to_2={statistics.median(ceilings):.3f}")
    print(f"RESULT dask_bytes_per_table_gauntlet={wire['gauntlet']:.1f}")
    print(f"RESULT dask_task_round_trip_ms={trip * 1e3:.3f}")
    sat = math.inf if scheduler <= 0 else 1 / scheduler
    print(f"RESULT dask_scheduler_tasks_per_second={sat:.0f}")


if __name__ == "__main__":
    main()
