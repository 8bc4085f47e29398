"""Many runs of one setup: seeds x settings, and a table of how often each solved.

``gaframe sweep --env maze --seeds 20 --vary "series_length=1|2|3|4|5|6"`` runs every
combination in its own run directory under ``--out`` (``OUT/series_length=4/seed-3/``) and
writes ``summary.csv``. The values of one ``--vary`` are separated by ``|``; a comma stays
inside a value, so ``--vary "course=oval|oval,chicane"`` compares one course with two at
once. Several ``--vary`` give every combination.

Per setting the summary holds: runs, runs solved with a 95% Wilson interval for the
solved share, runs solved in generation 1 (by the initial random population: the share
the GA did not have to work for) with its interval, the median generations and seconds
to solve (over the solved runs), and the median best fitness.

``sweep.json`` in ``--out`` records every run's configuration before the first run
starts. ``--resume`` finishes an interrupted sweep with the same settings: a run whose
``result.json`` is written is kept as it is, one with a checkpoint goes on from it
(``gaframe resume``: exactly the run an uncut sweep makes), one that never checkpointed
starts afresh; different settings are refused. ``--jobs J`` plays J whole runs at once,
this process and J - 1 forked workers, each run with its own (serial) evaluator inside;
every run depends only on its configuration, so the results are the same whatever J.
"""

from __future__ import annotations

import csv
import dataclasses
import itertools
import json
import math
import re
import shutil
import statistics
import sys
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass
from multiprocessing import get_all_start_methods, get_context
from pathlib import Path
from typing import Any, Callable

from gaframe.contract.errors import GaframeError, extended
from gaframe.contract.observed import flat_params
from gaframe.runtime.config import RunConfig, parse_sets, parse_value

FIELDS = set(RunConfig.field_names()) - {"options", "env", "seed"}
COLUMNS = ["setting", "runs", "solved", "solved_low", "solved_high", "solved_gen1", "gen1_low", "gen1_high",
           "median_generations", "median_seconds", "median_best_fitness"]
HELD_OUT = "median_test_fitness"  # a column only where the runs hold scenarios out (env option test=)
RECORD = "sweep.json"
#: 2 since gaframe 0.3.1: an unset mutation is not written (a game may suggest it, as it may the engine);
#: a format-1 record wrote the default operator out, and reads as unset.
RECORD_FORMAT = 2


@dataclass(frozen=True)
class Variation:
    key: str
    values: tuple[Any, ...]

    @classmethod
    def parse(cls, text: str) -> Variation:
        key, sep, raw = text.partition("=")
        if not sep or not key.strip() or not raw.strip():
            raise GaframeError(f"--vary takes KEY=V1|V2|..., got {text!r}")
        values = tuple(parse_value(v.strip()) for v in raw.split("|") if v.strip())
        return cls(key.strip().replace("-", "_"), values)

    def apply(self, config: RunConfig, value: Any) -> RunConfig:
        if self.key in FIELDS:
            return config.replace(**{self.key: value})
        return config.with_options(parse_sets([f"{self.key}={_toml(value)}"]))


def _toml(value: Any) -> str:
    return repr(value).lower() if isinstance(value, bool) else (f'"{value}"' if isinstance(value, str) else str(value))


def wilson(successes: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """The 95% Wilson score interval for a share of ``successes`` in ``n``: (low, high)."""
    if n <= 0:
        raise ValueError("wilson: n must be >= 1")
    p = successes / n
    denominator = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denominator
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denominator
    return max(0.0, centre - half), min(1.0, centre + half)


@dataclass(frozen=True)
class Planned:
    label: str
    config: RunConfig
    path: Path


def plan(base: RunConfig, variations: list[Variation], seeds: list[int], out: Path) -> list[Planned]:
    """Every run of the sweep; each setting is validated (built, not played) before any runs."""
    from gaframe.runtime.run import Run

    settings = list(itertools.product(*[[(v, x) for x in v.values] for v in variations])) or [()]
    runs: list[Planned] = []
    for setting in settings:
        config = base
        for variation, value in setting:
            config = variation.apply(config, value)
        label = ",".join(f"{v.key}={x}" for v, x in setting) or "base"
        Run(config.replace(seed=seeds[0]))  # validate every setting before running any (a seed changes nothing)
        for seed in seeds:
            runs.append(Planned(label, config.replace(seed=seed), out / label.replace("/", "_") / f"seed-{seed}"))
    return runs


def _record(runs: list[Planned], out: Path) -> dict[str, Any]:
    """What a ``--resume`` must match: each run's configuration, its trackers left out (they play nothing;
    a run started tracked stays tracked, its ``config.toml`` says so)."""
    played = lambda config: {k: v for k, v in config.to_dict().items() if k != "track"}  # noqa: E731
    return {"format": RECORD_FORMAT,
            "runs": [{"setting": r.label, "directory": str(r.path.relative_to(out)),
                      "config": json.loads(json.dumps(played(r.config), default=str))} for r in runs]}


def _upgraded(recorded: Any) -> Any:
    """A format-1 record (gaframe before 0.3.1) as this version records the same sweep: the default mutation
    it wrote out for a run that named none is the unset one (not written)."""
    if not isinstance(recorded, dict) or recorded.get("format") != 1:
        return recorded
    from gaframe.runtime.config import DEFAULT_MUTATION

    def upgraded(run: Any) -> Any:
        config = run.get("config") if isinstance(run, dict) else None
        if isinstance(config, dict) and config.get("mutation") == DEFAULT_MUTATION:
            return {**run, "config": {k: v for k, v in config.items() if k != "mutation"}}
        return run

    runs = [upgraded(r) for r in recorded.get("runs", [])]
    return {**recorded, "format": RECORD_FORMAT, "runs": runs}


def _finished(path: Path) -> bool:
    return (path / "result.json").exists() and (path / "elitist.json").exists()


def _one(config: RunConfig, path: str) -> None:
    """One run of the sweep, new or interrupted; its files say how it went."""
    from gaframe.runtime.run import Run

    where = Path(path)
    if _finished(where):
        return
    if where.exists() and not (where / "config.toml").exists():
        shutil.rmtree(where)  # killed before it wrote its configuration: nothing of it to keep
    run = Run.resume(where) if where.exists() else Run(config, where)
    try:
        run.execute()
    finally:  # a worker process may end without the interpreter's exit: what its trackers sent is stored
        run.tracking.wait(quiet=True)


def _result(path: Path) -> dict[str, Any]:
    try:
        return json.loads((path / "result.json").read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise GaframeError(f"{path / 'result.json'}: cannot read the run's result ({exc})") from None


def _whole(median: float) -> float | int:
    """A median of whole generations: an int when it is one (118, not 118.0), else the half it is (117.5)."""
    return int(median) if float(median).is_integer() else median


def summarize(runs: list[Planned]) -> list[dict[str, Any]]:
    """One row per setting, from the runs' ``result.json``."""
    rows = []
    for label in dict.fromkeys(r.label for r in runs):
        mine = [_result(r.path) for r in runs if r.label == label]
        solved = [r for r in mine if r["solved"]]
        first = [r for r in solved if r["generation_solved"] == 1]
        n = len(mine)
        low, high = wilson(len(solved), n)
        low1, high1 = wilson(len(first), n)
        rows.append({
            "setting": label,
            "runs": n,
            "solved": len(solved),
            "solved_low": round(low, 3),
            "solved_high": round(high, 3),
            "solved_gen1": len(first),
            "gen1_low": round(low1, 3),
            "gen1_high": round(high1, 3),
            "median_generations": _whole(statistics.median(r["generation_solved"] for r in solved)) if solved else "",
            "median_seconds": round(statistics.median(r["wall_seconds"] for r in solved), 3) if solved else "",
            "median_best_fitness": round(statistics.median(r["best_fitness"] for r in mine), 4),
            # the elitists on the held-out scenarios (env option test=); blank without them
            "median_test_fitness": (round(statistics.median(r["test_fitness"] for r in mine), 4)
                                    if all(r.get("test_fitness") is not None for r in mine) else ""),
        })
    return rows


def _context() -> Any:
    """Fork where it is safe (Linux): workers start with this process's imports and compiled kernels."""
    return get_context("fork" if sys.platform.startswith("linux") and "fork" in get_all_start_methods()
                       else "spawn")


def seed_range(text: str) -> list[int]:
    """``--seeds``: ``N`` is seeds 0..N-1, ``FIRST-LAST`` the seeds FIRST..LAST (both included)."""
    match = re.fullmatch(r"\s*(\d+)\s*(?:-\s*(\d+)\s*)?", text)
    if match is not None:
        first, last = match.groups()
        low, high = (int(first), int(last)) if last is not None else (0, int(first) - 1)
        if low <= high:
            return list(range(low, high + 1))
    raise GaframeError(f"--seeds must be a count N >= 1 (seeds 0..N-1) or a range FIRST-LAST with "
                       f"FIRST <= LAST (e.g. 200-399), got {text!r}")


def _play(todo: list[Planned], jobs: int, finished: Callable[[Planned], None]) -> None:
    """Play the runs ``todo``, ``jobs`` at a time, calling ``finished(run)`` after each."""
    if jobs > 1 and len(todo) > 1:
        # J - 1 forked workers, and this process plays runs too: one fork fewer, and its runs touch
        # no copied-on-write pages (a forked worker's run costs about a tenth more CPU)
        queue, workers = list(reversed(todo)), min(jobs, len(todo)) - 1
        with ProcessPoolExecutor(workers, mp_context=_context()) as pool:
            pending: dict[Any, Planned] = {}
            try:
                while queue or pending:
                    # each worker's run and the next, but only one each near the end, so that no worker is
                    # left with two runs while this process has none
                    ahead = 2 * workers if len(queue) > 2 * workers else workers
                    while queue and len(pending) < ahead:
                        r = queue.pop()
                        pending[pool.submit(_one, r.config, str(r.path))] = r
                    if queue:
                        r = queue.pop()
                        _one(r.config, str(r.path))
                        finished(r)
                    ready, _ = wait(pending, timeout=0 if queue else None, return_when=FIRST_COMPLETED)
                    for future in ready:
                        r = pending.pop(future)
                        future.result()
                        finished(r)
            except BaseException:
                for future in pending:
                    future.cancel()
                raise
    else:
        for r in todo:
            _one(r.config, str(r.path))
            finished(r)


def sweep(base: RunConfig, variations: list[Variation], seeds: list[int], out: Path, jobs: int = 1,
          resume: bool = False, progress: Callable[[int, int, int], None] | None = None,
          report: Callable[[str], None] | None = None) -> list[dict[str, Any]]:
    """Run (or, with ``resume``, finish) the sweep and write ``summary.csv``; returns its rows.

    ``progress(done, total, solved)`` is called once before the first run and after each.
    ``report`` is the 0.2 callback (one line per finished run), kept for old callers.
    """
    out = Path(out)
    if jobs < 1:
        raise GaframeError(f"--jobs must be >= 1, got {jobs}")
    record_path = out / RECORD
    if out.exists() and not resume:
        raise GaframeError(f"sweep directory {str(out)!r} already exists; choose another --out, "
                           f"or pass --resume to finish that sweep")
    if resume and not out.exists():
        raise GaframeError(f"no sweep to resume in {str(out)!r}: it does not exist; drop --resume to start it")
    if resume and not record_path.exists():
        raise GaframeError(f"{str(out)!r} holds no {RECORD}: not a sweep directory (or one made before "
                           f"gaframe recorded its sweeps), so it cannot be resumed")
    recorded: Any = None
    if resume:
        try:
            recorded = json.loads(record_path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise GaframeError(f"{record_path}: cannot read it ({exc})") from None
        recorded = _upgraded(recorded)
    runs = plan(base, variations, seeds, out)
    record = _record(runs, out)
    if resume:
        if recorded != record:
            mine = {r["directory"]: r["config"] for r in record["runs"]}
            theirs = {r["directory"]: r["config"] for r in recorded.get("runs", [])}
            if set(mine) != set(theirs):
                extra = sorted(set(mine) ^ set(theirs))[0]
                what = (f"settings or seeds differ: it holds {len(theirs)} runs, this command makes {len(mine)}, "
                        f"and {extra} is in only one of them")
            else:
                d = next(k for k in mine if mine[k] != theirs[k])
                keys = sorted(k for k in set(mine[d]) | set(theirs[d]) if mine[d].get(k) != theirs[d].get(k))
                what = f"run {d} differs in {', '.join(keys)}"
            raise GaframeError(f"{str(out)!r} was swept with other settings ({what}); resume it with the "
                               f"command that started it, or choose another --out")
    else:
        out.mkdir(parents=True)
        record_path.write_text(json.dumps(record, indent=1) + "\n", encoding="utf-8")

    tracking = None
    if base.track:  # a parent record for the sweep where the tracker keeps one; every run takes its options
        from gaframe.runtime.registry import get_registry
        from gaframe.runtime.tracking import SweepTracking

        tracking = SweepTracking(base, get_registry())
        extra = tracking.start_sweep(out, {"directory": str(out), "runs": len(runs),
                                           "params": flat_params(base.to_dict()),
                                           "vary": {v.key: list(v.values) for v in variations}})
        runs = [dataclasses.replace(r, config=r.config.with_tracks(options=extra)) for r in runs]

    total, done, solved = len(runs), 0, 0
    todo = []
    for r in runs:
        if _finished(r.path):
            done += 1
            solved += bool(_result(r.path)["solved"])
        else:
            todo.append(r)

    def finished(r: Planned) -> None:
        nonlocal done, solved
        done += 1
        solved += bool(_result(r.path)["solved"])
        if progress:
            progress(done, total, solved)
        if report:
            report(f"run {done}/{total} done")

    try:
        if progress:
            progress(done, total, solved)
        _play(todo, jobs, finished)
    except GaframeError as exc:  # a run met a mistake: its one line, and what became of the sweep
        if not resume and all(p.is_dir() or p.name == RECORD for p in out.rglob("*")):
            shutil.rmtree(out, ignore_errors=True)  # nothing ran to the end or kept a checkpoint: leave nothing
            raise extended(exc, "; no sweep directory was kept") from exc.__cause__
        raise extended(exc, f"; the sweep's other runs are kept in {str(out)!r}: finish it with the same command "
                            f"and --resume") from exc.__cause__
    rows = summarize(runs)
    with open(out / "summary.csv", "w", newline="", encoding="utf-8") as fh:
        held_out = [HELD_OUT] if any(row.get(HELD_OUT, "") != "" for row in rows) else []
        writer = csv.DictWriter(fh, fieldnames=COLUMNS + held_out, lineterminator="\n", extrasaction="ignore")
        writer.writeheader()
        writer.writerows(rows)
    if tracking is not None:
        tracking.finish_sweep(rows, out)
    return rows
