"""Many runs of one setup: seeds x settings, and a table of how often each solved.

``gaframe sweep --env maze --seeds 20 --vary "series_length=1|2|3|4|5|6"`` runs
every combination in its own run directory under ``--out`` and writes
``summary.csv``: per setting, runs solved, median generations and seconds to
solve (over the solved runs), and the median best fitness.
"""

from __future__ import annotations

import csv
import itertools
import statistics
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from multiprocessing import get_context
from pathlib import Path
from typing import Any, Callable

from gaframe.config import RunConfig, parse_sets, parse_value
from gaframe.errors import GaframeError

FIELDS = set(RunConfig.field_names()) - {"options", "env", "seed"}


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


def _one(args: tuple[RunConfig, str]) -> dict[str, Any]:
    from gaframe.run import Run

    config, out = args
    result = Run(config, out).execute()
    return {"solved": result.solved, "generation_solved": result.generation_solved,
            "wall_seconds": result.wall_seconds, "best_fitness": result.best_fitness,
            "generations": result.generations}


def sweep(base: RunConfig, variations: list[Variation], seeds: list[int], out: Path, jobs: int = 1,
          report: Callable[[str], None] = print) -> list[dict[str, Any]]:
    if out.exists():
        raise GaframeError(f"sweep directory {str(out)!r} already exists; choose another --out")
    settings = list(itertools.product(*[[(v, x) for x in v.values] for v in variations])) or [()]
    plan: list[tuple[str, RunConfig, str]] = []
    for setting in settings:
        config = base
        for variation, value in setting:
            config = variation.apply(config, value)
        label = ",".join(f"{v.key}={x}" for v, x in setting) or "base"
        for seed in seeds:
            run_config = config.replace(seed=seed)
            from gaframe.run import Run

            Run(run_config)  # validate every combination before running any
            plan.append((label, run_config, str(out / label.replace("/", "_") / f"seed-{seed}")))
    out.mkdir(parents=True)
    jobs_args = [(c, o) for _, c, o in plan]
    if jobs > 1:
        with ProcessPoolExecutor(jobs, mp_context=get_context("spawn")) as pool:
            results = list(pool.map(_one, jobs_args))
    else:
        results = []
        for i, job in enumerate(jobs_args, 1):
            results.append(_one(job))
            report(f"run {i}/{len(jobs_args)} done")
    rows = []
    for label in dict.fromkeys(p[0] for p in plan):
        mine = [r for p, r in zip(plan, results) if p[0] == label]
        solved = [r for r in mine if r["solved"]]
        rows.append({
            "setting": label,
            "runs": len(mine),
            "solved": len(solved),
            "median_generations": statistics.median(r["generation_solved"] for r in solved) if solved else "",
            "median_seconds": round(statistics.median(r["wall_seconds"] for r in solved), 3) if solved else "",
            "median_best_fitness": round(statistics.median(r["best_fitness"] for r in mine), 4),
        })
    with open(out / "summary.csv", "w", newline="", encoding="utf-8") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]), lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)
    return rows
