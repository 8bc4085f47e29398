"""What `gaframe run` adds per generation to bare ask/tell: fitness cache, checkpoint, history.

The platformer's 8192-bit table (n = 12, k = 2, m = 1), population 100, the default GA
(tournament 3, one-point 0.9, per-bit 0.05, elitism 1). So that the bookkeeping is not lost
in the game's own time, the fitness comes from a cheap evaluator registered for this
benchmark (``onemax``: the share of 1 bits, computed on the whole population, never reaching
the target): then

- bare: ``engine.ask()``, the same evaluator, ``engine.tell()``, for ``--generations``;
- ``Run(config, out=DIR).execute()`` with that evaluator: the fitness cache (the kernel
  evaluates only genomes it has not seen this generation and the last), the contract checks,
  the history rows, observers, the checkpoint (at most once a second, and at the stop).

Per generation, ``--rounds`` runs each, interleaved; the run's generations are timed from its
first finished generation to its last (observer timestamps), so building the game and writing
the final files are outside, and inside the same run the time its engine's ask and tell and
its evaluator take is timed too: the rest is the bookkeeping, measured against the work of
the same generations (on a shared machine, two separate runs differ by more than the
bookkeeping). Prints the table (the separate bare loop's best run for reference) and, last,
``RESULT bookkeeping_pct=<median over runs of bookkeeping / (GA + evaluator) * 100>`` (goal:
at most 10).

    .venv/bin/python benchmarks/bookkeeping.py [--rounds 7] [--generations 300]
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import gaframe
from gaframe import EvaluatorSpec


class OneMaxEvaluator:
    """The share of 1 bits of each genome, for the whole population at once (never 1.0 here)."""

    def __init__(self, problem) -> None:
        self.problem = problem

    def evaluate(self, genomes: np.ndarray, seed: int) -> np.ndarray:
        return np.count_nonzero(genomes, axis=1) / (genomes.shape[1] + 1.0)

    def close(self) -> None:
        pass


class BenchPlugin:
    @staticmethod
    @gaframe.hookimpl
    def gaframe_evaluators():
        yield EvaluatorSpec(name="onemax", factory=f"{Path(__file__).stem}:OneMaxEvaluator",
                            summary="the share of 1 bits (benchmarks/bookkeeping.py)")


def config(generations: int, seed: int):
    from gaframe.runtime.config import RunConfig

    return RunConfig(env="platformer", evaluator="onemax", generations=generations, seed=seed, target=1.0,
                     validation=0)


def registry():
    from gaframe.runtime.registry import Provider, get_registry

    reg = get_registry()
    if "bench:onemax" not in reg._providers:
        reg.register(BenchPlugin, "bench:onemax", Provider("gaframe-benchmarks", "0"))
    return reg


def bare(generations: int, seed: int) -> float:
    """Seconds per generation of ask, evaluate, tell: the engine Run builds, without Run."""
    from gaframe.runtime.run import Run

    run = Run(config(generations, seed), registry=registry(), write=False)
    engine, evaluator = run.engine, OneMaxEvaluator(None)
    start = time.perf_counter()
    for _ in range(generations):
        engine.tell(evaluator.evaluate(engine.ask(), 0))
    return (time.perf_counter() - start) / generations


class Timed:
    """The run's engine's ask and tell, timed: what the GA itself takes inside the run. The two methods
    are replaced on the engine itself (instance attributes), so every other attribute the run reads
    (``generation``, ``state``) is the engine's own, at its own cost: a wrapping object's
    ``__getattr__`` would count its detour as bookkeeping."""

    def __init__(self, engine) -> None:
        self.seconds = 0.0
        ask, tell = engine.ask, engine.tell

        def timed_ask():
            start = time.perf_counter()
            try:
                return ask()
            finally:
                self.seconds += time.perf_counter() - start

        def timed_tell(fitness):
            start = time.perf_counter()
            try:
                return tell(fitness)
            finally:
                self.seconds += time.perf_counter() - start

        engine.ask, engine.tell = timed_ask, timed_tell


def whole(generations: int, seed: int, out: Path) -> tuple[float, float]:
    """Seconds per generation of Run.execute's loop (from the first finished generation to the last),
    and of the GA and the evaluator inside those generations."""
    from gaframe.runtime.run import Run

    stamps: list[tuple[float, float]] = []
    run = Run(config(generations, seed), out=out, registry=registry(),
              on_generation=lambda stats: stamps.append((time.perf_counter(), inner())))
    engine = Timed(run.engine)
    # the class the run builds its evaluator from: the registry imports this file as `bookkeeping`, which,
    # run as a script, is not this module (`__main__`): timing `OneMaxEvaluator` here would miss it
    factory = run.registry.spec("evaluator", "onemax").load()
    evaluate = factory.evaluate
    spent = [0.0]

    def timed_evaluate(self, genomes, seed):
        start = time.perf_counter()
        try:
            return evaluate(self, genomes, seed)
        finally:
            spent[0] += time.perf_counter() - start

    def inner() -> float:
        return engine.seconds + spent[0]

    factory.evaluate = timed_evaluate
    try:
        run.execute()
    finally:
        factory.evaluate = evaluate
    assert len(stamps) == generations and run.generation_solved is None
    assert spent[0] > 0, "the evaluator was not timed"
    (t0, i0), (t1, i1) = stamps[0], stamps[-1]
    return (t1 - t0) / (generations - 1), (i1 - i0) / (generations - 1)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=7)
    parser.add_argument("--generations", type=int, default=300)
    args = parser.parse_args()
    sys.path.insert(0, str(Path(__file__).parent))  # the evaluator's factory: bookkeeping:OneMaxEvaluator
    folder = Path(tempfile.mkdtemp(prefix="bookkeeping-"))
    try:
        whole(20, 99, folder / "warm")
        bare(20, 99)
        b, w, inside, pct = [], [], [], []
        for r in range(args.rounds):
            b.append(bare(args.generations, r))
            loop, work = whole(args.generations, r, folder / f"r{r}")
            w.append(loop)
            inside.append(work)
            pct.append(100 * (loop - work) / work)
        print(f"{'8192 bits, population 100':<44} {'ms / generation':>16}   ({args.rounds} runs of "
              f"{args.generations} generations, interleaved)")
        print(f"{'bare ask, evaluate, tell (best run)':<44} {min(b) * 1e3:>16.3f}")
        print(f"{'gaframe run, its loop (best run)':<44} {min(w) * 1e3:>16.3f}")
        k = int(np.argsort(pct)[len(pct) // 2])
        print(f"{'  of which the GA and the evaluator':<44} {inside[k] * 1e3:>16.3f}   (median run)")
        print(f"{'  of which the bookkeeping':<44} {(w[k] - inside[k]) * 1e3:>16.3f}   "
              f"{pct[k]:.1f}% over the GA and the evaluator")
        print(f"RESULT bookkeeping_pct={statistics.median(pct):.1f}")
    finally:
        shutil.rmtree(folder, ignore_errors=True)


if __name__ == "__main__":
    main()
