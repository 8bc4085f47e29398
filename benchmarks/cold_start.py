"""A whole `gaframe run` from a cold process against the imports the game cannot avoid.

Interleaved, ``--rounds`` times: ``python -c "import numpy, numba, pymunk"`` (the vehicle's own
imports, the floor) and ``gaframe run --env vehicle --set course=pillars --seed S`` with the
default evaluator (a new process each, run directory and ``trajectory.png`` written, numba's
cache already filled by an untimed first run). Prints the medians, then where the time of one
run goes: the imports (``python -X importtime``, top-level modules) and, from ``cProfile`` of
another run (which slows everything by a similar factor), the share of numba's cache load,
the evolution, the elitist's replay, writing the run directory and drawing the picture; and
how long the process takes to exit after its last ``atexit`` handler (the interpreter's
shutdown: once numba has loaded a kernel, its last garbage collections took about 0.25 s,
which ``gaframe``'s command line now skips, see ``gaframe.cli._quick_exit``). Last line: ``RESULT cold_run_vs_imports=<median run / median imports>`` (goal: at most 2.5).

    .venv/bin/python benchmarks/cold_start.py [--rounds 7]
"""

from __future__ import annotations

import argparse
import pstats
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

PYTHON = sys.executable
GAFRAME = str(Path(sys.executable).with_name("gaframe"))
RUN = ["run", "--env", "vehicle", "--set", "course=pillars", "--quiet"]
FLOOR = "import numpy, numba, pymunk"


def timed(command: list[str]) -> float:
    start = time.perf_counter()
    subprocess.run(command, check=True, capture_output=True)
    return time.perf_counter() - start


def imports(folder: Path) -> list[tuple[str, float]]:
    """Top-level imports of one run and their seconds, from -X importtime, largest first."""
    done = subprocess.run([PYTHON, "-X", "importtime", GAFRAME, *RUN, "--seed", "1", "--out", str(folder / "imp")],
                          capture_output=True, text=True, check=True)
    top = []
    for line in done.stderr.splitlines():
        if not line.startswith("import time:") or "|" not in line:
            continue
        _, cumulative, name = line.split("|")
        if name.startswith(" ") and not name.startswith("  ") and cumulative.strip().isdigit():  # top level
            top.append((name.strip(), int(cumulative) / 1e6))
    return sorted(top, key=lambda x: -x[1])


PHASES = {  # profile entry (file suffix, function) -> phase
    "numba: load the cached kernels (or compile)": [("numba/core/dispatcher.py", "_compile_for_args")],
    "evolution (evaluate, breed)": [("gaframe/run.py", "_evaluate"), ("gaframe/run.py", "_tell"),
                                    ("gaframe/run.py", "_ask")],
    "build the task (game, components)": [("gaframe/evaluation.py", "build")],
    "replay the elitist (reference path)": [("gaframe/evaluation.py", "play")],
    "write the run directory": [("gaframe/store.py", "atomic_write"), ("gaframe/store.py", "create")],
    "draw trajectory.png": [("gaframe/evaluation.py", "draw")],
}


EXIT_STAMP = ("import atexit, sys, time; atexit.register(lambda: sys.stderr.write(f'EXIT {time.time()}\\n')); "
              "{code}")


def shutdown(code: str, args: list[str], rounds: int = 3) -> float:
    """Median seconds from the last atexit handler to the process's end (the first registered runs last);
    ``{r}`` in ``args`` is the round."""
    seconds = []
    for r in range(rounds):
        done = subprocess.run([PYTHON, "-c", EXIT_STAMP.replace("{code}", code), *(a.replace("{r}", str(r)) for a in args)],
                              capture_output=True, text=True, check=True)
        end = time.time()
        stamp = [line for line in done.stderr.splitlines() if line.startswith("EXIT ")][-1]
        seconds.append(end - float(stamp.split()[1]))
    return statistics.median(seconds)


def profile(folder: Path) -> tuple[float, dict[str, float]]:
    out = folder / "profile.out"
    subprocess.run([PYTHON, "-m", "cProfile", "-o", str(out), GAFRAME, *RUN, "--seed", "1", "--out",
                    str(folder / "prof")], check=True, capture_output=True)
    stats = pstats.Stats(str(out)).stats  # type: ignore[attr-defined]
    total = max(ct for (_, _, _, ct, _) in stats.values())
    phases = {}
    for phase, entries in PHASES.items():
        seconds = 0.0
        for (file, _, function), (_, _, _, cumulative, _) in stats.items():
            if any(file.endswith(suffix) and function == name for suffix, name in entries):
                seconds += cumulative
        phases[phase] = seconds
    # the numba load happens inside the first evaluation and the task build inside Run(): not twice
    phases["evolution (evaluate, breed)"] -= phases["numba: load the cached kernels (or compile)"]
    return total, phases


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=7)
    args = parser.parse_args()
    folder = Path(tempfile.mkdtemp(prefix="cold_start-"))
    try:
        subprocess.run([GAFRAME, *RUN, "--seed", "0", "--out", str(folder / "warm")], check=True)  # numba's cache
        floor, runs = [], []
        for r in range(args.rounds):
            floor.append(timed([PYTHON, "-c", FLOOR]))
            runs.append(timed([GAFRAME, *RUN, "--seed", str(r + 1), "--out", str(folder / f"r{r}")]))
        f, w = statistics.median(floor), statistics.median(runs)
        print(f"python -c \"{FLOOR}\"{'':>4} {f:6.3f} s   (median of {args.rounds}, interleaved)")
        print(f"gaframe {' '.join(RUN[:-1])}   {w:6.3f} s   {w / f:.2f}x")
        top = imports(folder)
        print("\nimports of one run (python -X importtime, top-level modules, s):")
        print("  total " + f"{sum(s for _, s in top):.3f}: " + ", ".join(f"{n} {s:.3f}" for n, s in top[:8]))
        total, phases = profile(folder)
        print(f"\nphases of one profiled run (cProfile, {total:.3f} s in all, the profiler's overhead included):")
        for phase, seconds in phases.items():
            print(f"  {phase:<45} {seconds:6.3f} s  {100 * seconds / total:5.1f}%")
        rest = total - sum(phases.values())
        print(f"  {'imports and the rest':<45} {rest:6.3f} s  {100 * rest / total:5.1f}%")
        exits = (shutdown(FLOOR, []), shutdown("from gaframe.cli import main; main()",
                                                 [*RUN, "--seed", "1", "--out", str(folder / "exit{r}")]))
        print(f"\nexit after the last atexit handler (median of 3): the imports {exits[0]:.3f} s, "
              f"the run {exits[1]:.3f} s")
        print(f"RESULT cold_run_vs_imports={w / f:.2f}")
    finally:
        shutil.rmtree(folder, ignore_errors=True)


if __name__ == "__main__":
    main()
