"""What tracking adds to time-to-solve: the same runs untracked, with ``--track tensorboard``, with
``--track mlflow`` and with both, interleaved seed by seed in this one process.

Per game and seed, the wall time of ``Run(config, out=DIR).execute()`` with the defaults a user gets
and target 1.0 (what ``time_to_solve.py`` times for gaframe), for each tracking setting in turn; the
runs play the same generations whatever is tracked (the tests check it), so the difference is what
tracking costs. MLflow logs to a SQLite store in a temporary folder (MLflow's own default kind of
store), made by the untimed warm-up runs, as are the imports; TensorBoard to the run directory.

Prints one row per game: the median seconds of each setting and the median of the per-seed
overheads in percent, then how the cost splits into what each run pays once and what each
generation pays, and last ``RESULT tracking_overhead_<tracker>=<percent over every game's seeds>``.

    .venv/bin/python benchmarks/tracking.py [--seeds 10] [--games vehicle,maze,platformer]
    .venv/bin/python benchmarks/tracking.py --cli [--rounds 3]

``--cli`` times the whole command instead, as a user types it, in a new process each time and
alternately: ``gaframe run --env vehicle --seed 1 -q`` with nothing, ``--track tensorboard`` and
``--track mlflow`` (MLflow's default store in a temporary working directory, made by an untimed
first run), and prints the median seconds of each.
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

GAMES = {"vehicle": ("vehicle", 1), "maze": ("maze", 5), "platformer": ("platformer", 1)}


def settings(store: str) -> dict[str, dict]:
    mlflow = {"tracking_uri": store, "artifact_location": store[len("sqlite:///"):] + ".artifacts"}
    return {"none": {}, "tensorboard": {"tensorboard": {}}, "mlflow": {"mlflow": mlflow},
            "both": {"mlflow": mlflow, "tensorboard": {}}}


def timed(env: str, m: int, seed: int, track: dict, out: Path) -> tuple[float, int, float]:
    """The run's seconds to its result, its generations, and the seconds after the result until its
    trackers had stored everything (MLflow writes from a process of its own: ``wait()``, what
    ``gaframe run`` does before it exits)."""
    from gaframe.runtime.config import RunConfig
    from gaframe.runtime.run import Run

    config = RunConfig.from_mapping({"env": env, "series_length": m, "seed": seed, "target": 1.0, "track": track},
                                    where="benchmark")
    start = time.perf_counter()
    run = Run(config, out=out)
    result = run.execute()
    took = time.perf_counter() - start
    run.tracking.wait()
    return took, result.generations, time.perf_counter() - start - took


def split(work: Path, store: str) -> dict[str, tuple[float, float]]:
    """Each tracker's own methods (start, log a generation after another, finish) on a maze run's
    real view and result: the ms of a run of 1 generation (what a run pays once) and the ms each
    further generation adds, from runs of 1 and of 201 generations (medians of 5)."""
    import numpy as np

    from gaframe.contract.observed import GenerationStats
    from gaframe.runtime.config import RunConfig
    from gaframe.runtime.registry import get_registry
    from gaframe.runtime.run import Run

    run = Run(RunConfig.from_mapping({"env": "maze", "seed": 1, "generations": 3}, where="benchmark"),
              out=work / "split")
    result = run.execute()
    view = run.view
    fitness = np.random.default_rng(0).random(100)
    rows = [GenerationStats.of({**dict(run.search.history[-1]), "generation": g}, 201) for g in range(1, 202)]
    out = {}
    for name, options in (("tensorboard", {"logdir": str(work / "split-tb")}), 
                          ("mlflow", settings(store)["mlflow"]["mlflow"])):
        took: dict[int, list[float]] = {1: [], 201: []}
        for _ in range(5):
            for count in took:
                tracker = get_registry().create("tracker", name, options)
                start = time.perf_counter()
                tracker.start(view, None)
                for row in rows[:count]:
                    tracker.log(row, fitness)
                tracker.finish(view, result, [])
                took[count].append(time.perf_counter() - start)
                if hasattr(tracker, "wait"):  # untimed: the writer's work, on the other core
                    tracker.wait()
        once = statistics.median(took[1])
        out[name] = (1000 * once, 1000 * (statistics.median(took[201]) - once) / 200)
    return out


def whole_command(rounds: int) -> None:
    gaframe = str(Path(sys.executable).with_name("gaframe"))
    work = Path(tempfile.mkdtemp(prefix="gaframe-tracking-cli-"))
    flags = {"none": [], "tensorboard": ["--track", "tensorboard"], "mlflow": ["--track", "mlflow"]}
    try:
        base = [gaframe, "run", "--env", "vehicle", "--seed", "1", "-q"]
        subprocess.run([*base, "--out", "warm", "--track", "mlflow", "--track", "tensorboard"], cwd=work, check=True,
                       capture_output=True)
        took: dict[str, list[float]] = {name: [] for name in flags}
        for round_ in range(rounds):
            for name, extra in flags.items():
                start = time.perf_counter()
                subprocess.run([*base, "--out", f"{name}-{round_}", *extra], cwd=work, check=True, capture_output=True)
                took[name].append(time.perf_counter() - start)
        none = statistics.median(took["none"])
        for name, values in took.items():
            print(f"{' '.join(['gaframe run --env vehicle --seed 1 -q', *flags[name]]):60s} "
                  f"{statistics.median(values):6.2f} s  (+{statistics.median(values) - none:.2f} s)")
    finally:
        shutil.rmtree(work, ignore_errors=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--games", default="vehicle,maze,platformer")
    parser.add_argument("--cli", action="store_true", help="time the whole command instead")
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    if args.cli:
        whole_command(args.rounds)
        return
    work = Path(tempfile.mkdtemp(prefix="gaframe-tracking-"))
    store = f"sqlite:///{work / 'mlflow.db'}"
    try:
        variants = settings(store)
        overheads: dict[str, list[float]] = {name: [] for name in variants if name != "none"}
        stored: dict[str, list[float]] = {name: [] for name in overheads}  # to the result and the store's last write
        print(f"{'game':12s} " + " ".join(f"{name + ' s':>14s}" for name in variants)
              + "   " + " ".join(f"{name + ' %':>14s}" for name in overheads)
              + "   " + " ".join(f"{name + ' stored %':>18s}" for name in overheads) + "   generations")
        for game in args.games.split(","):
            env, m = GAMES[game]
            for name, track in variants.items():  # untimed: imports, numba's cache, the store's tables
                timed(env, m, 0, track, work / f"warm-{game}-{name}")
            seconds: dict[str, list[float]] = {name: [] for name in variants}
            mine: dict[str, list[float]] = {name: [] for name in overheads}
            mine_stored: dict[str, list[float]] = {name: [] for name in overheads}
            generations = []
            for seed in range(1, args.seeds + 1):
                plays = {}
                for name, track in variants.items():
                    plays[name] = timed(env, m, seed, track, work / f"{game}-{seed}-{name}")
                    seconds[name].append(plays[name][0])
                assert len({g for _, g, _ in plays.values()}) == 1, f"{game} seed {seed}: tracking changed the run"
                generations.append(plays["none"][1])
                for name in overheads:
                    mine[name].append(100 * (plays[name][0] / plays["none"][0] - 1))
                    mine_stored[name].append(100 * ((plays[name][0] + plays[name][2]) / plays["none"][0] - 1))
            for name in overheads:
                overheads[name].extend(mine[name])
                stored[name].extend(mine_stored[name])
            print(f"{game:12s} " + " ".join(f"{statistics.median(seconds[n]):14.4f}" for n in variants) + "   "
                  + " ".join(f"{statistics.median(mine[n]):13.1f}%" for n in overheads) + "   "
                  + " ".join(f"{statistics.median(mine_stored[n]):17.1f}%" for n in overheads)
                  + f"   median {statistics.median(generations):g}")
        for name, (once, each) in split(work, store).items():
            print(f"{name}: {once:.2f} ms for a run of one generation, {1000 * each:.1f} us each generation more")
        for name, values in overheads.items():
            print(f"RESULT tracking_overhead_{name}={statistics.median(values):.1f}%")
        for name, values in stored.items():
            print(f"RESULT tracking_overhead_until_stored_{name}={statistics.median(values):.1f}%")
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
