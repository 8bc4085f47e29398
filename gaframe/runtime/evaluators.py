"""The kernel's own evaluators (``serial``, ``processes``) and the choice of the default one.

Every individual of a generation meets the same episode seed (common random numbers), so fitness
depends only on the genome and the generation's seed, never on which worker evaluated it.
"""

from __future__ import annotations

import os
import signal
import sys
import warnings
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from multiprocessing import get_context
from pathlib import Path
from typing import Any

import numpy as np

from gaframe.contract.errors import GaframeError, PluginError
from gaframe.runtime.problem import Problem, Task


class SerialEvaluator:
    """Evaluate in this process. The reference every other evaluator must match."""

    def __init__(self, problem: Problem) -> None:
        self.task = problem.task()

    def evaluate(self, genomes: np.ndarray, seed: int) -> np.ndarray:
        return self.task.evaluate(genomes, seed)

    def outcome(self, genomes: np.ndarray, seed: int, wants: tuple[str, ...]) -> tuple[np.ndarray, Any]:
        """Fitness and what an engine that ``wants`` more saw (:meth:`Task.outcome`)."""
        return self.task.outcome(genomes, seed, wants)

    def close(self) -> None:
        pass


_worker_task: Task | None = None


def die_with_parent(parent: int) -> None:
    """End this worker process when the run's process ends, even by SIGKILL (Linux; elsewhere a no-op).

    Without it a killed run leaves its workers (and multiprocessing's resource tracker, which
    waits for them) alive, blocked on a queue nobody will write to.
    """
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGKILL, 0, 0, 0)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):  # pragma: no cover - not Linux
        return
    if os.getppid() != parent:  # the run ended before the line above took effect
        os._exit(1)


def _init_worker(problem: Problem, parent: int = 0) -> None:
    global _worker_task
    if parent:
        die_with_parent(parent)
    warnings.simplefilter("ignore")  # the run's own process has shown them already
    # Ctrl-C in a terminal reaches the whole process group: the run's process decides what
    # it means (stop at the end of the generation, or checkpoint and exit), not each worker
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _worker_task = problem.build()


def _evaluate_chunk(genomes: np.ndarray, seed: int, first: int | np.ndarray = 0, bits: int = 0) -> np.ndarray:
    """A chunk's fitness in a worker; ``first``: the population's index of its first genome, or of each;
    ``bits`` > 0: the genomes come packed 8 bits a byte (``numpy.packbits``), each of ``bits`` bits."""
    assert _worker_task is not None
    task, genomes = _worker_task, _unpacked(genomes, bits)
    return _placed(lambda start: task.evaluate(genomes, seed, start), first)


def _outcome_chunk(genomes: np.ndarray, seed: int, wants: tuple[str, ...], first: int | np.ndarray = 0,
                   bits: int = 0) -> Any:
    assert _worker_task is not None
    task, genomes = _worker_task, _unpacked(genomes, bits)
    return _placed(lambda start: task.outcome(genomes, seed, wants, start), first)


def _unpacked(genomes: np.ndarray, bits: int) -> np.ndarray:
    return np.unpackbits(genomes, axis=1, count=bits) if bits else genomes


def _placed(play: Any, first: int | np.ndarray) -> Any:
    """``play(first)`` on a chunk whose genomes stand in the population from ``first`` on, or (an array) at the
    places ``first`` holds: then an error that names a genome by its place in the chunk names it by its
    place in the population."""
    if not isinstance(first, np.ndarray):
        return play(first)
    try:
        return play(0)
    except PluginError as exc:
        if "genome" not in exc.where:
            raise
        where = {**exc.where, "genome": int(first[exc.where["genome"]])}
        raise PluginError(exc.kind, exc.message, exc.who, where, exc.tail) from exc.__cause__


#: frac(i x GOLDEN) spreads any run of consecutive i most evenly over [0, 1) (see :func:`spread`).
GOLDEN = (5 ** 0.5 - 1) / 2


def spread(count: int) -> np.ndarray:
    """The genomes of a population of ``count`` in an order whose every stretch is a sample of the whole:
    sorted by the fractional part of i times the golden ratio. A GA's population keeps its kinds together
    (the elites and their offspring side by side, a good table playing long episodes where a bad one
    crashes at once), so consecutive chunks would take unequal times; stretches of this order hold about
    their share of each run of i."""
    return np.argsort((np.arange(count) * GOLDEN) % 1.0, kind="stable")


def stretches(count: int, chunks: int) -> list[tuple[int, int]]:
    """(start, stop) in the :func:`spread` order of ``chunks`` chunks of ``count`` genomes (at most one a genome,
    each at least one), the first three times the size of the last, falling evenly: the workers take them
    in order, so a generation ends on small ones."""
    chunks = max(1, min(chunks, count))
    weights = np.linspace(1.5, 0.5, chunks) if chunks > 1 else np.ones(1)
    edges = np.round(np.concatenate([[0], np.cumsum(weights)]) / weights.sum() * (count - chunks)).astype(int)
    edges += np.arange(chunks + 1)
    return list(zip(edges[:-1].tolist(), edges[1:].tolist()))


def importing_main_again() -> bool:
    """Is this a worker process importing the user's script again, before it starts its work?

    multiprocessing's spawn (the processes evaluator, Dask's local workers) runs the main module
    once more in every new worker; a script that starts a run outside an
    ``if __name__ == "__main__":`` block starts it again there, which a worker must not do.
    """
    import multiprocessing

    return bool(getattr(multiprocessing.current_process(), "_inheriting", False))  # spawn's flag, as it checks it


def unguarded_hint() -> str:
    """What to say where workers died: the script they imported again, if it started a run unguarded."""
    main = sys.modules.get("__main__")
    path = getattr(main, "__file__", None)
    try:
        source = Path(path).read_text(encoding="utf-8") if path else ""
    except OSError:
        source = ""
    if source and "__main__" not in source:
        return (f" (each worker imports {path} again, which starts the run again: put the run under "
                f"if __name__ == \"__main__\":)")
    return ""


def free_cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - macOS
        return os.cpu_count() or 1


class ProcessEvaluator:
    """Evaluate in a pool of worker processes, the population split into chunks.

    ``workers`` defaults to the free cores; ``chunks_per_worker`` (default 2)
    balances uneven episodes. Each chunk is a sample of the whole population
    (:func:`spread`), the largest first (:func:`stretches`). Each worker builds
    the problem once.
    """

    def __init__(self, problem: Problem, workers: int = 0, chunks_per_worker: int = 2) -> None:
        if workers < 0 or chunks_per_worker < 1:
            raise GaframeError("evaluator 'processes': workers must be >= 0 and chunks_per_worker >= 1")
        self.workers = workers or free_cores()
        self.chunks = self.workers * chunks_per_worker
        problem.task()  # fail here, with a clear error, not in a worker (built once: the run has it already)
        self.pool = ProcessPoolExecutor(
            max_workers=self.workers,
            mp_context=get_context("spawn"),
            initializer=_init_worker,
            initargs=(problem, os.getpid()),
        )

    def evaluate(self, genomes: np.ndarray, seed: int) -> np.ndarray:
        parts, rows = self._mapped(_evaluate_chunk, genomes, seed)
        return np.concatenate(parts)[rows]

    def outcome(self, genomes: np.ndarray, seed: int, wants: tuple[str, ...]) -> tuple[np.ndarray, Any]:
        """Fitness and what an engine that ``wants`` more saw, chunk by chunk in the workers."""
        from gaframe.contract.outcome import Outcome

        parts, rows = self._mapped(_outcome_chunk, genomes, seed, wants)
        return np.concatenate([p[0] for p in parts])[rows], Outcome.concatenate([p[1] for p in parts]).take(rows)

    def _mapped(self, work: Any, genomes: np.ndarray, seed: int, *more: Any) -> tuple[list[Any], np.ndarray]:
        """``work`` on each chunk in the pool, and ``rows``: the row of each genome in the chunks' results,
        concatenated. A chunk is a stretch of the :func:`spread` order, the largest first (``stretches``)."""
        order = spread(len(genomes))
        places = [order[start:stop] for start, stop in stretches(len(genomes), self.chunks)]
        # each chunk gathered and packed 8 bits a byte at once: the chunks wait to be sent as an eighth of the
        # population, not as a second copy of it (and an eighth of the bytes crosses to the workers)
        parts = [np.packbits(genomes[p], axis=1) for p in places]
        extra = [[m] * len(parts) for m in more]
        rows = np.empty(len(genomes), dtype=np.intp)
        rows[order] = np.arange(len(genomes))  # the chunks concatenated are the genomes in the spread order
        bits = [genomes.shape[1]] * len(parts)
        try:
            return list(self.pool.map(work, parts, [seed] * len(parts), *extra, places, bits)), rows
        except BrokenProcessPool:
            raise PluginError("evaluator", f"a worker process ended before it returned its fitness{unguarded_hint()}; "
                                           f"or a worker ran out of memory or was killed; --evaluator serial plays "
                                           f"in this process") from None

    def close(self) -> None:
        self.pool.shutdown(wait=True, cancel_futures=True)


#: A generation that plays longer than this (seconds, in one process) goes to a process pool: its
#: workers take about a second to start (spawn, import, build the game), which a few such
#: generations win back on two cores; a shorter one stays in this process.
POOL_GENERATION_SECONDS = 0.25


def default_evaluator(task: Task | None = None, population: int = 100) -> str:
    """The evaluator that is fastest here for this task, as measured on the built-in games.

    ``serial`` where the game's batch path plays the population (a process pool only adds
    start-up and pickling), where only one core is free, or where a generation is short;
    ``processes`` where episodes are played one at a time in Python and a generation of
    ``population`` genomes would take longer than ``POOL_GENERATION_SECONDS``, as
    :func:`generation_seconds` estimates by playing a few random genomes (a tenth of a second
    or so). ``benchmarks/evaluators.py`` measures both and checks this choice.
    """
    if (task is not None and task.fast) or free_cores() < 2:
        return "serial"
    if task is None:
        return "processes"
    return "processes" if generation_seconds(task, population) > POOL_GENERATION_SECONDS else "serial"


def generation_seconds(task: Task, population: int, budget: float = 0.1, most: int = 4) -> float:
    """A generation's seconds in one process, estimated from random genomes played one after the other
    (at most ``most`` of them, or fewer once ``budget`` seconds have passed; the median genome's time
    times ``population``). They draw from their own
    generator and play seed 0, so the run's results do not change; a genome that fails here makes it
    0 (serial), so the run itself reports the failure where it always does."""
    import time

    genomes = task.layout.random(most, np.random.default_rng(0))
    start, seconds = time.perf_counter(), []
    try:
        for genome in genomes:
            began = time.perf_counter()
            task.evaluate(genome[None, :], 0)
            seconds.append(time.perf_counter() - began)
            if time.perf_counter() - start > budget:
                break
    except Exception:  # noqa: BLE001
        return 0.0
    return float(np.median(seconds)) * population  # the median: a busy machine's pauses do not decide
