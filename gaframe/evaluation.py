"""Genomes -> fitness: the problem a run poses, and the kernel's two evaluators.

A :class:`Problem` names its parts (environment, perception, codec, fitness
and their options), so it pickles as a few strings and any worker process
can build it from the installed plugins. A :class:`Task` is a built Problem.

Every individual of a generation meets the same episode seed (common random
numbers), so fitness depends only on the genome and the generation's seed,
never on which worker evaluated it.
"""

from __future__ import annotations

import os
import warnings
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from multiprocessing import get_context
from typing import Any, Mapping

import numpy as np

from gaframe.errors import GaframeError
from gaframe.rollout import Episode, Episodes, rollout
from gaframe.table import TableLayout


@dataclass(frozen=True)
class Problem:
    """What to play, by component names and options; picklable."""

    env: str
    perception: str
    codec: str
    fitness: str
    series_length: int
    options: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)

    def component_options(self, kind: str) -> dict[str, Any]:
        return dict(self.options.get(kind, {}))

    def build(self) -> Task:
        from gaframe.registry import get_registry

        registry = get_registry()
        env_spec = registry.spec("environment", self.env)
        env = registry.create("environment", self.env, self.component_options("env"))
        perception = registry.create("perception", self.perception, self.component_options("perception"))
        codec = registry.create("codec", self.codec, self.component_options("codec"))
        fitness = registry.create("fitness", self.fitness, self.component_options("fitness"))
        fast = (
            hasattr(env, "rollout_batch")
            and self.perception == env_spec.perception
            and self.codec == env_spec.codec
            and not self.component_options("perception")
            and not self.component_options("codec")
        )
        return Task(self, env, perception, codec, fitness, fast)


@dataclass
class Task:
    """A built problem: live components, ready to play genomes."""

    problem: Problem
    env: Any
    perception: Any
    codec: Any
    fitness: Any
    fast: bool

    def __post_init__(self) -> None:
        n, k = getattr(self.perception, "n", None), getattr(self.codec, "k", None)
        self.layout = TableLayout(n=n, k=k, m=self.problem.series_length)  # type: ignore[arg-type]
        names = list(getattr(self.codec, "names", []))
        if len(names) != 1 << self.layout.k:
            raise GaframeError(
                f"codec {self.problem.codec!r} names {len(names)} actions; a {self.layout.k}-bit "
                f"codec must name all {1 << self.layout.k} codes"
            )
        self.scenarios = int(getattr(self.env, "scenarios", 1))
        self.aggregate = getattr(self.env, "aggregate", "mean")
        if self.aggregate not in ("mean", "min"):
            raise GaframeError(f"environment {self.problem.env!r}: aggregate must be 'mean' or 'min'")

    def episodes(self, tables: np.ndarray, seed: int, scenario: int) -> Episodes:
        if self.fast:
            return self.env.rollout_batch(tables, seed=seed, scenario=scenario)
        options = {"scenario": scenario}
        return Episodes.stack(
            [rollout(self.env, self.perception, t, self.codec, seed=seed, options=options) for t in tables]
        )

    def score(self, episodes: Episodes) -> np.ndarray:
        values = np.asarray(self.fitness(episodes), dtype=np.float64)
        if values.shape != (len(episodes),) or not np.all((values >= 0) & (values <= 1)):
            raise GaframeError(
                f"fitness {self.problem.fitness!r} must give one value in [0, 1] per episode, "
                f"got shape {values.shape}, range [{np.nanmin(values)}, {np.nanmax(values)}]"
            )
        return values

    def evaluate(self, genomes: np.ndarray, seed: int) -> np.ndarray:
        """Fitness of each genome: its scenarios' fitness, combined by mean or min."""
        tables = self.layout.decode(genomes)
        return self.combine(np.stack([self.score(self.episodes(tables, seed, s)) for s in range(self.scenarios)]))

    def combine(self, scores: np.ndarray) -> np.ndarray:
        """(scenarios, ...) fitness -> one per genome: the mean or the minimum over scenarios."""
        return scores.mean(axis=0) if self.aggregate == "mean" else scores.min(axis=0)

    def play(self, genome: np.ndarray, seed: int) -> list[Episode]:
        """Replay one genome on every scenario, recording each step (for plots and reports)."""
        table = self.layout.decode(genome)
        return [
            rollout(self.env, self.perception, table, self.codec, seed=seed,
                    options={"scenario": s}, record=True)
            for s in range(self.scenarios)
        ]

    def fitness_of(self, episodes: list[Episode]) -> float:
        return float(self.combine(np.array([self.score(Episodes.stack([e]))[0] for e in episodes])))


class SerialEvaluator:
    """Evaluate in this process. The reference every other evaluator must match."""

    def __init__(self, problem: Problem) -> None:
        self.task = problem.build()

    def evaluate(self, genomes: np.ndarray, seed: int) -> np.ndarray:
        return self.task.evaluate(genomes, seed)

    def close(self) -> None:
        pass


_worker_task: Task | None = None


def _init_worker(problem: Problem) -> None:
    global _worker_task
    warnings.simplefilter("ignore")  # the run's own process has shown them already
    _worker_task = problem.build()


def _evaluate_chunk(genomes: np.ndarray, seed: int) -> np.ndarray:
    assert _worker_task is not None
    return _worker_task.evaluate(genomes, seed)


def free_cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - macOS
        return os.cpu_count() or 1


class ProcessEvaluator:
    """Evaluate in a pool of worker processes, the population split into chunks.

    ``workers`` defaults to the free cores; ``chunks_per_worker`` (default 2)
    balances uneven episodes. Each worker builds the problem once.
    """

    def __init__(self, problem: Problem, workers: int = 0, chunks_per_worker: int = 2) -> None:
        if workers < 0 or chunks_per_worker < 1:
            raise GaframeError("evaluator 'processes': workers must be >= 0 and chunks_per_worker >= 1")
        self.workers = workers or free_cores()
        self.chunks = self.workers * chunks_per_worker
        problem.build()  # fail here, with a clear error, not in a worker
        self.pool = ProcessPoolExecutor(
            max_workers=self.workers,
            mp_context=get_context("spawn"),
            initializer=_init_worker,
            initargs=(problem,),
        )

    def evaluate(self, genomes: np.ndarray, seed: int) -> np.ndarray:
        parts = [p for p in np.array_split(genomes, min(self.chunks, len(genomes))) if len(p)]
        return np.concatenate(list(self.pool.map(_evaluate_chunk, parts, [seed] * len(parts))))

    def close(self) -> None:
        self.pool.shutdown(wait=True, cancel_futures=True)


def default_evaluator() -> str:
    """``processes`` where more than one core is free, else ``serial``."""
    return "processes" if free_cores() > 1 else "serial"
