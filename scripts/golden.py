"""Golden runs: the same bytes out before and after a refactor.

    python scripts/golden.py record DIR     # play every case into DIR (through the command line only)
    python scripts/golden.py compare A B    # the cases of A and B, file for file

Each case is a user-visible command (``gaframe run``, ``resume``, ``sweep``, ``gaframe.evolve``),
so the script runs unchanged against any version of the kernel: record with the commit before a
change, record with the change, compare. Compared byte for byte: ``history.csv`` (its ``seconds``
column left out), ``elitist.json``, ``result.json`` (``wall_seconds``, ``versions`` and
``directory`` left out), ``config.toml``, a sweep's ``summary.csv`` (``median_seconds`` left
out). Exit status 0 when every file of every case is the same, 1 otherwise; one line per case.

The cases: each of the three games with the serial and with the processes evaluator, a run
killed with SIGKILL after its first checkpoint and resumed, a two-seed sweep, a gym-bridge run
(FrozenLake), a run from Python (``gaframe.evolve``), and a platformer run resumed for 3 more
generations with the large-population paths (packed breeding, a packed fitness cache) forced on.
"""

from __future__ import annotations

import csv
import io
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

BIN = Path(sys.executable).with_name("gaframe")
SMALL = ["--generations", "6", "--population", "40", "--seed", "3", "--quiet"]

RUNS: dict[str, list[str]] = {}
for env, extra in (("vehicle", []), ("platformer", []), ("maze", ["-m", "5"])):
    for evaluator in ("serial", "processes"):
        RUNS[f"{env}-{evaluator}"] = ["run", "--env", env, *extra, "--evaluator", evaluator, *SMALL]
RUNS["vehicle-reference"] = ["run", "--env", "vehicle", "--rollout", "reference", "--evaluator", "serial",
                             "--generations", "3", "--population", "20", "--seed", "5", "--quiet"]
RUNS["maze-rounds"] = ["run", "--env", "maze", "-m", "5", "--rounds", "3", "--generations", "4",
                       "--population", "30", "--seed", "2", "--quiet"]
RUNS["gym-frozenlake"] = ["run", "--env", "gym", "--set", "id=FrozenLake-v1", "--set", "is_slippery=false",
                          "--generations", "5", "--population", "30", "--seed", "4", "--quiet"]
KILLED = ["run", "--env", "maze", "-m", "5", "--evaluator", "serial", "--generations", "150", "--seed", "1",
          "--quiet"]  # solved in generation 121, about 2 s: killed after its first checkpoint (at 1 s)
SWEEP = ["sweep", "--env", "maze", "--seeds", "1-2", "--generations", "5", "--population", "30",
         "--vary", "series_length=2|3", "--jobs", "2"]
# the large-population paths (the GA breeding from packed parents, the fitness cache and the checkpoint's cache
# kept packed: 100,000 tables of 8192 bits) at a size the golden runs can afford, by setting their thresholds to 0
# in a command run from Python (an older version without them ignores the settings): a run, then its resume
PACKED = ("import sys, gaframe_ga.engine as e, gaframe.runtime.cache as c; e.PACK_BYTES = c.PACK_BYTES = 0; "
          "from gaframe.cli import main; sys.argv[0] = 'gaframe'; main()")
PACKED_RUN = ["run", "--env", "platformer", "--set", "level=gauntlet", "--evaluator", "serial", "--generations", "3",
              "--population", "40", "--seed", "6", "--quiet"]
PYTHON = ("import gaframe; r = gaframe.evolve('maze', seed=9, generations=5, population=30, series_length=3);"
          "r.save({out!r})")


def gaframe(*args: str, **kw: object) -> subprocess.CompletedProcess:
    return subprocess.run([str(BIN), *args], capture_output=True, text=True, **kw)  # type: ignore[call-overload]


def record(root: Path) -> None:
    root.mkdir(parents=True, exist_ok=False)
    for name, args in RUNS.items():
        done = gaframe(*args, "--out", str(root / name))
        print(f"{name}: exit {done.returncode}", done.stderr.strip()[-300:])
    # killed once it has a checkpoint, then resumed
    out = root / "killed-resumed"
    proc = subprocess.Popen([str(BIN), *KILLED, "--out", str(out)], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    while proc.poll() is None and not (out / "checkpoint.npz").exists():
        time.sleep(0.05)
    time.sleep(0.1)
    killed_at = "finished before the kill" if proc.poll() is not None else "killed"
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    done = gaframe("resume", str(out), "--quiet")
    print(f"killed-resumed: {killed_at}, resume exit {done.returncode}", done.stderr.strip()[-300:])
    done = gaframe(*SWEEP, "--out", str(root / "sweep"))
    print(f"sweep: exit {done.returncode}", done.stderr.strip()[-300:])
    out = root / "packed-resumed"
    for args in ([*PACKED_RUN, "--out", str(out)], ["resume", str(out), "--generations", "6", "--quiet"]):
        done = subprocess.run([sys.executable, "-c", PACKED, *args], capture_output=True, text=True)
        print(f"packed-resumed: {args[0]} exit {done.returncode}", done.stderr.strip()[-300:])
    done = subprocess.run([sys.executable, "-c", PYTHON.format(out=str(root / "python"))],
                          capture_output=True, text=True)
    print(f"python: exit {done.returncode}", done.stderr.strip()[-300:])


def _csv_without(text: str, drop: set[str]) -> str:
    rows = list(csv.DictReader(io.StringIO(text)))
    if not rows:
        return text
    keep = [k for k in rows[0] if k not in drop]
    out = io.StringIO()
    writer = csv.DictWriter(out, keep, extrasaction="ignore", lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    return out.getvalue()


def normalized(path: Path) -> str:
    text = path.read_text()
    if path.name == "history.csv":
        return _csv_without(text, {"seconds"})
    if path.name == "summary.csv":
        return _csv_without(text, {"median_seconds"})
    if path.name == "result.json":
        data = json.loads(text)
        for key in ("wall_seconds", "versions", "directory"):
            data.pop(key, None)
        return json.dumps(data, indent=1, sort_keys=True)
    return text


COMPARED = ("history.csv", "elitist.json", "result.json", "config.toml", "summary.csv")


def compared_files(case: Path) -> list[Path]:
    return sorted(p.relative_to(case) for p in case.rglob("*") if p.name in COMPARED)


def keys_apart(left: Path, right: Path, files: list[str]) -> str:
    """For JSON files that differ: the top-level keys whose values differ, or that only one side has."""
    keys: set[str] = set()
    for name in files:
        if name.endswith(".json"):
            x, y = (json.loads(normalized(side / name)) for side in (left, right))
            keys |= {k for k in set(x) | set(y) if x.get(k, "<absent>") != y.get(k, "<absent>")}
    return f" (keys: {', '.join(sorted(keys))})" if keys else ""


def compare(a: Path, b: Path) -> int:
    cases = sorted({p.name for p in a.iterdir() if p.is_dir()} | {p.name for p in b.iterdir() if p.is_dir()})
    bad = 0
    for case in cases:
        left, right = a / case, b / case
        if not left.is_dir() or not right.is_dir():
            print(f"{case}: only in {a if left.is_dir() else b}")
            bad += 1
            continue
        files = compared_files(left)
        if files != compared_files(right):
            print(f"{case}: different files: {[str(f) for f in files]} against "
                  f"{[str(f) for f in compared_files(right)]}")
            bad += 1
            continue
        differ = [str(f) for f in files if normalized(left / f) != normalized(right / f)]
        if differ:
            bad += 1
            print(f"{case}: DIFFERENT {', '.join(differ)}{keys_apart(left, right, differ)}")
        else:
            print(f"{case}: identical ({len(files)} files: {', '.join(sorted({f.name for f in files}))})")
    print(f"{len(cases) - bad} of {len(cases)} cases identical")
    return 1 if bad else 0


def main() -> int:
    if len(sys.argv) == 3 and sys.argv[1] == "record":
        record(Path(sys.argv[2]))
        return 0
    if len(sys.argv) == 4 and sys.argv[1] == "compare":
        return compare(Path(sys.argv[2]), Path(sys.argv[3]))
    print(__doc__.strip().splitlines()[2:4], file=sys.stderr)
    return 2


if __name__ == "__main__":
    os.environ.setdefault("PYTHONHASHSEED", "0")
    sys.exit(main())
