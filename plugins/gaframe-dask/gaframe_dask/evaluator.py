"""Genomes -> fitness on a Dask cluster.

With no ``address`` an embedded ``LocalCluster`` of ``workers`` processes
(default: the free cores) is started and stopped with the run. With
``address="tcp://host:8786"`` the evaluator connects to a running scheduler;
its workers need the same gaframe plugins installed. The problem is
broadcast to every worker once; each worker builds it once and keeps it.
Chunks are played with the generation's seed, so the result does not depend
on how many workers there are or which one played which chunk.
"""

from __future__ import annotations

import logging
import warnings

from typing import Any

import numpy as np

from gaframe import GaframeError, Problem, Task, free_cores

_tasks: dict[str, Task] = {}


def _task(problem: Problem) -> Task:
    key = repr(problem)
    if key not in _tasks:
        with warnings.catch_warnings():  # the run's own process has shown them already, in one line each
            warnings.simplefilter("ignore")
            _tasks[key] = problem.build()
    return _tasks[key]


def _evaluate(problem: Problem, genomes: np.ndarray, seed: int, first: int = 0) -> np.ndarray:
    return _task(problem).evaluate(genomes, seed, first)


def _outcome(problem: Problem, genomes: np.ndarray, seed: int, wants: tuple[str, ...], first: int = 0) -> Any:
    return _task(problem).outcome(genomes, seed, wants, first)


def _cluster(workers: int) -> Any:
    """A LocalCluster whose processes ignore Ctrl-C: a terminal sends it to the whole process group,
    and the run's process decides what it means (checkpoint, one line, exit); workers that took
    it too would each print a traceback. An ignored signal stays ignored in the processes started.

    Its logs are silenced below CRITICAL: what goes wrong in an evaluation reaches the run as the
    exception it is (one line), and what a worker logs at ERROR is its own shutdown race (a
    heartbeat to a scheduler closed a moment before it, after Ctrl-C), not something to act on."""
    import signal
    import threading

    from dask.distributed import LocalCluster

    main = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN) if main else None
    try:
        return LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
                            silence_logs=logging.CRITICAL)
    finally:
        if main:
            signal.signal(signal.SIGINT, previous)


class DaskEvaluator:
    def __init__(self, problem: Problem, address: str = "", workers: int = 0, chunks_per_worker: int = 2,
                 timeout: float = 60.0) -> None:
        from dask.distributed import Client

        if workers < 0 or chunks_per_worker < 1:
            raise GaframeError("evaluator 'dask': workers must be >= 0 and chunks_per_worker >= 1")
        problem.build()  # a bad problem fails here, with the kernel's clear error
        self.cluster = None
        try:
            if address:
                self.client = Client(address, timeout=timeout)
            else:
                self.cluster = _cluster(workers or free_cores())
                self.client = Client(self.cluster)
        except (OSError, TimeoutError) as exc:
            raise GaframeError(f"evaluator 'dask': cannot reach a scheduler at {address!r} ({exc})") from None
        self.workers = max(1, len(self.client.scheduler_info()["workers"]))
        self.chunks = self.workers * chunks_per_worker
        self.problem = self.client.scatter(problem, broadcast=True)

    def evaluate(self, genomes: np.ndarray, seed: int) -> np.ndarray:
        return np.concatenate(self._gathered(_evaluate, genomes, seed))

    def outcome(self, genomes: np.ndarray, seed: int, wants: tuple[str, ...]) -> tuple[np.ndarray, Any]:
        """Fitness and what an engine that ``wants`` more saw (``Task.outcome``), chunk by chunk on the workers."""
        from gaframe import Outcome

        parts = self._gathered(_outcome, genomes, seed, wants)
        return np.concatenate([p[0] for p in parts]), Outcome.concatenate([p[1] for p in parts])

    def _gathered(self, work: Any, genomes: np.ndarray, seed: int, *more: Any) -> list[Any]:
        parts = [p for p in np.array_split(genomes, min(self.chunks, len(genomes))) if len(p)]
        firsts = np.cumsum([0] + [len(p) for p in parts[:-1]]).tolist()  # so an error names the genome
        futures = [self.client.submit(work, self.problem, p, seed, *more, f, pure=False) for p, f in zip(parts, firsts)]
        try:
            return self.client.gather(futures)
        except KeyboardInterrupt:  # Ctrl-C: the run says so in one line; Dask's own complaints would follow it
            for name in ("asyncio", "distributed", "tornado"):
                logging.getLogger(name).setLevel(logging.CRITICAL + 1)
            self.client.cancel(futures)
            raise

    def close(self) -> None:
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()
