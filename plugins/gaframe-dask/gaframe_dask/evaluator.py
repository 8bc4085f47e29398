"""Genomes -> fitness on a Dask cluster.

With no ``address`` an embedded ``LocalCluster`` of ``workers`` processes
(default: the free cores) is started and stopped with the run. With
``address="tcp://host:8786"`` the evaluator connects to a running scheduler;
its workers need the same gaframe plugins installed. The problem is
broadcast to every worker once; each worker builds it once and keeps it.
Chunks are played with the generation's seed, so the result does not depend
on how many workers there are, which one played which chunk, or whether a
worker died and its chunk was played again elsewhere.

What crosses the wire per generation is each chunk's genomes packed 8 bits a
byte (``numpy.packbits``), never decoded tables: an 8192-bit table is 1 KB.

The chunks: with ``chunks_per_worker=0`` (the default) they are chosen by
measurement. The evaluator times the scheduler's round trip of an empty task,
and its time a task with many in flight, when it starts, plays the first two
generations as ``FIRST_CHUNKS_PER_WORKER`` chunks a worker (the first builds
the game on each worker), and from the second on, after each generation, splits
each worker's share of the next into as many chunks as keep the tasks' overhead
(the round trips, the scheduler's work) under ``OVERHEAD_SHARE`` of the
generation just played (at most ``MOST_CHUNKS_PER_WORKER``): more chunks balance
uneven episodes and lose less to a dead worker, fewer waste less on the
scheduler; as episodes grow longer over a run, the chunks grow more. A number
>= 1 fixes it instead. Each chunk is a sample of the whole population (``spread``),
the largest first (``_gathered``), so the chunks take about their sizes' time
and a generation ends on small ones.
"""

from __future__ import annotations

import dataclasses
import logging
import time
import warnings

from typing import Any

import numpy as np

from gaframe import GaframeError, PluginError, Problem, Task, free_cores, spread, stretches

_tasks: dict[str, Task] = {}


def _task(problem: Problem) -> Task:
    key = repr(problem)
    if key not in _tasks:
        with warnings.catch_warnings():  # the run's own process has shown them already, in one line each
            warnings.simplefilter("ignore")
            _tasks[key] = problem.build()
    return _tasks[key]


#: The chunks of a generation are as many as keep the tasks' overhead under this share of a chunk's time ...
OVERHEAD_SHARE = 0.05
#: ... and at most this many a worker ...
MOST_CHUNKS_PER_WORKER = 16
#: ... after the first two generations, played with this many a worker (the second one timed).
FIRST_CHUNKS_PER_WORKER = 4


def _evaluate(problem: Problem, packed: np.ndarray, bits: int, seed: int, first: int = 0,
              count: int = 0) -> np.ndarray:
    genomes = np.unpackbits(packed, axis=1, count=bits)
    return _located(lambda f: _task(problem).evaluate(genomes, seed, f), first, count)


def _outcome(problem: Problem, packed: np.ndarray, bits: int, seed: int, wants: tuple[str, ...],
             first: int = 0, count: int = 0) -> Any:
    genomes = np.unpackbits(packed, axis=1, count=bits)
    return _located(lambda f: _task(problem).outcome(genomes, seed, wants, f), first, count)


def chunk_sizes(count: int, chunks: int) -> np.ndarray:
    """The sizes of the chunks :func:`gaframe.stretches` gives ``count`` genomes in ``chunks`` (each at least
    1, the first three times the last): the workers take the chunks in order, so the generation ends on
    small ones, and the worker that finishes its last chunk early waits for a small one, not a large one."""
    return np.array([stop - start for start, stop in stretches(count, chunks)])


def _located(play: Any, first: int, count: int) -> Any:
    """``play(first)`` on a chunk: the genomes ``spread(count)[first:]``, or (``count`` 0) the population's
    from ``first`` on. An error that names a genome by its place in the chunk names it by its place in the
    population instead."""
    if count == 0:
        return play(first)
    try:
        return play(0)
    except PluginError as exc:
        if "genome" not in exc.where:
            raise
        where = {**exc.where, "genome": int(spread(count)[first + exc.where["genome"]])}
        located = PluginError(exc.kind, exc.message, exc.who, where, exc.tail)
        raise located from exc.__cause__


def _interleaved(outcome: Any, order: np.ndarray) -> Any:
    """An :class:`~gaframe.Outcome` of the chunks concatenated, rows back in the population's order
    (``order[i]`` is the concatenation's row of genome i): every array of one row a table is taken."""
    rows = lambda v: v[order] if isinstance(v, np.ndarray) else v  # noqa: E731
    return dataclasses.replace(outcome, **{f.name: rows(getattr(outcome, f.name)) for f in dataclasses.fields(outcome)
                                           if f.name != "info"}, info={k: v[order] for k, v in outcome.info.items()})


def _nothing() -> None:
    return None


def chunks_for(generation_seconds: float, task_seconds: float, workers: int, scheduler_seconds: float = 0.0) -> int:
    """The chunks of a generation whose play took ``generation_seconds`` on ``workers`` workers, where a
    task's round trip is ``task_seconds`` and the scheduler spends ``scheduler_seconds`` on each task it
    hands out: as many a worker as keep both the round trips (k of them a worker) and the
    scheduler's work (k * workers tasks) under OVERHEAD_SHARE of the generation, from 1 to
    MOST_CHUNKS_PER_WORKER a worker."""
    budget = OVERHEAD_SHARE * generation_seconds
    per_worker = int(budget / max(task_seconds, 1e-6))
    if scheduler_seconds > 0:
        per_worker = min(per_worker, int(budget / (scheduler_seconds * workers)))
    return workers * max(1, min(MOST_CHUNKS_PER_WORKER, per_worker))


#: Dask's settings for the embedded cluster, whose scheduler, nannies and workers share this machine's cores
#: with the episodes: no statistical profiler sampling each worker's thread every 10 ms (what a dashboard
#: shows; the embedded cluster has none), the event loops' tick every 0.5 s instead of 20 ms, the system
#: monitor every 2 s instead of 0.5 s and the nanny's memory check every second instead of 0.1 s. On 2
#: cores they cut the cluster's own CPU from 14-16% of the tasks' to 7.5-8% (``benchmarks/dask_scale.py``).
QUIET = {"distributed.worker.profile.enabled": False, "distributed.admin.tick.interval": "500ms",
         "distributed.admin.system-monitor.interval": "2s", "distributed.worker.memory.monitor-interval": "1s"}


def _cluster(workers: int) -> Any:
    """A LocalCluster whose processes ignore Ctrl-C: a terminal sends it to the whole process group,
    and the run's process decides what it means (checkpoint, one line, exit); workers that took
    it too would each print a traceback. An ignored signal stays ignored in the processes started.
    Its processes keep their own bookkeeping down (``QUIET``): they share the machine's cores with the
    work.

    Its logs are silenced below CRITICAL: what goes wrong in an evaluation reaches the run as the
    exception it is (one line), and what a worker logs at ERROR is its own shutdown race (a
    heartbeat to a scheduler closed a moment before it, after Ctrl-C), not something to act on."""
    import signal
    import threading

    from dask.distributed import LocalCluster

    import dask

    main = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN) if main else None
    try:
        with dask.config.set(QUIET):
            # no dashboard; the scheduler's HTTP server (its health and metrics routes, which it starts even
            # then) on a free port, not 8787: two runs at once, or a cluster already there, do not clash
            return LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
                                scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
                                silence_logs=logging.CRITICAL)
    finally:
        if main:
            signal.signal(signal.SIGINT, previous)


class DaskEvaluator:
    def __init__(self, problem: Problem, address: str = "", workers: int = 0, chunks_per_worker: int = 0,
                 timeout: float = 60.0) -> None:
        from dask.distributed import Client

        if workers < 0 or chunks_per_worker < 0:
            raise GaframeError("evaluator 'dask': workers must be >= 0 and chunks_per_worker >= 0 (0: chosen by "
                               "measurement)")
        problem.task()  # a bad problem fails here, with the kernel's clear error (the run's, if it built it)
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
        self.problem = self.client.scatter(problem, broadcast=True)
        #: the chunks of a generation: fixed, or (0) FIRST_CHUNKS_PER_WORKER a worker until a generation is timed
        self.measured = chunks_per_worker == 0
        self.chunks = self.workers * (chunks_per_worker or FIRST_CHUNKS_PER_WORKER)
        self._played = 0
        self.task_seconds, self.scheduler_seconds = self._task_seconds() if self.measured else (0.0, 0.0)

    def _task_seconds(self) -> tuple[float, float]:
        """A task's overhead here: the median round trip of an empty task through the scheduler (of five, after
        one to warm up), and the scheduler's time a task with 50 of them in flight."""
        times = []
        for _ in range(6):
            start = time.perf_counter()
            self.client.submit(_nothing, pure=False).result()
            times.append(time.perf_counter() - start)
        start = time.perf_counter()
        self.client.gather([self.client.submit(_nothing, pure=False) for _ in range(50)])
        return float(np.median(times[1:])), (time.perf_counter() - start) / 50

    def evaluate(self, genomes: np.ndarray, seed: int) -> np.ndarray:
        parts, order = self._gathered(_evaluate, genomes, seed)
        return np.concatenate(parts)[order]

    def outcome(self, genomes: np.ndarray, seed: int, wants: tuple[str, ...]) -> tuple[np.ndarray, Any]:
        """Fitness and what an engine that ``wants`` more saw (``Task.outcome``), chunk by chunk on the workers."""
        from gaframe import Outcome

        parts, order = self._gathered(_outcome, genomes, seed, wants)
        return (np.concatenate([p[0] for p in parts])[order],
                _interleaved(Outcome.concatenate([p[1] for p in parts]), order))

    def _gathered(self, work: Any, genomes: np.ndarray, seed: int, *more: Any) -> tuple[list[Any], np.ndarray]:
        """What ``work`` gives for each chunk, and where genome i's row is in their concatenation.

        The chunks are stretches of the population in the :func:`spread` order, largest first
        (:func:`chunk_sizes`). A population keeps its kinds together (an engine puts its elites and their
        offspring side by side, and a good table drives long): consecutive stretches of it would differ
        in time by more than the chunks' count evens out, and the generation would wait for the slowest.
        Spread, each chunk gets its share of each kind, and takes about its size's time."""
        count = len(genomes)
        order = spread(count)
        bits = genomes.shape[1]
        start = time.perf_counter()
        futures = [self.client.submit(work, self.problem, np.packbits(genomes[order[a:b]], axis=1), bits, seed,
                                      *more, a, count, pure=False)
                   for a, b in stretches(count, max(1, min(self.chunks, count)))]
        try:
            gathered = self.client.gather(futures)
            if self.measured:  # the first chunks until a generation is timed (the first builds the game on
                self._played += 1  # each worker), then the next generation's from each one played
                if self._played >= 2:
                    self.chunks = chunks_for(time.perf_counter() - start, self.task_seconds, self.workers,
                                             self.scheduler_seconds)
            return gathered, np.argsort(order)
        except KeyboardInterrupt:  # Ctrl-C: the run says so in one line; Dask's own complaints would follow it
            for name in ("asyncio", "distributed", "tornado"):
                logging.getLogger(name).setLevel(logging.CRITICAL + 1)
            self.client.cancel(futures)
            raise

    def close(self) -> None:
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()
