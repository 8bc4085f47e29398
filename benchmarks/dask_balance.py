"""How the Dask evaluator's chunks balance uneven episodes, replayed without the machine's noise.

    .venv/bin/python benchmarks/dask_balance.py [--generations 8] [--step-us 40] [--task-ms 3] [--build 0.5]

The run of ``dask_scale.py``'s 1- against 2-worker part (``gaframe run --env vehicle --rollout reference
--seed 2 --population 200 --set course=pillars,chicane,hairpin --set laps=5``) is played once, serially in
this process, recording each table's steps in each generation (the sum over its three courses'
episodes). A table's cost is its steps at ``--step-us`` microseconds a step (about what this serial run
takes, the whole run's seconds over its steps, which it prints; fixed, so the table is the same in every
sitting); each chunk's cost is its tables' plus ``--task-ms`` for the task. The chunks are then handed,
in the order they are submitted, to whichever of W workers is free first (what the scheduler's queue
does; each worker's first chunk also builds the game, ``--build`` seconds), and a generation lasts until
the last one is done. Its chunks' count is what the evaluator chooses (``chunks_for``, from the
generation before, with a 10.5 ms round trip and 2 ms of the scheduler a task, as measured here).

Three ways to fill the chunks: ``consecutive`` (``numpy.array_split``, gaframe-dask up to 0.3.1),
``dealt`` like cards (chunk j holds genomes j, j + k, ...) and ``spread, largest first`` (stretches of
the golden-ratio order ``spread``, the first three times the last: gaframe-dask 0.4.0). Prints, for 2,
4 and 8 workers, the seconds of the generations, the loss against a perfect split (the tables' cost
over W, plus the build) and the speedup over one worker. The machine's drift, which moves a real run's
seconds by up to 2x, does not enter: the costs are steps. Last, the same for the kernel's ``processes``
evaluator's fixed 2 chunks a worker, consecutive as gaframe 0.3.4 split them, against the spread order
(gaframe 0.3.5's ``gaframe.stretches``, which gaframe-dask 0.4.1 uses too).
"""

from __future__ import annotations

import argparse
import heapq
import time
import warnings

import numpy as np


def recorded_steps(generations: int) -> tuple[list[np.ndarray], float]:
    """Each generation's steps per table, and the seconds a step of this serial run."""
    from gaframe.runtime import problem
    from gaframe.runtime.config import RunConfig
    from gaframe.runtime.run import Run

    played: list[np.ndarray] = []
    episodes = problem.Task.episodes

    def recording(self, tables, seed, scenario, first=0):  # instrumentation: the steps of every episode played
        done = episodes(self, tables, seed, scenario, first)
        played.append(np.asarray(done.steps))
        return done

    problem.Task.episodes = recording
    config = RunConfig.from_mapping({"env": "vehicle", "rollout": "reference", "seed": 2, "generations": generations,
                                     "population": 200, "evaluator": "serial", "validation": 0,
                                     "options": {"env": {"course": "pillars,chicane,hairpin", "laps": 5}}},
                                    where="benchmark")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        start = time.perf_counter()
        Run(config, out=None).execute()
        seconds = time.perf_counter() - start
    problem.Task.episodes = episodes
    courses = 3  # each evaluation plays the population's tables once on each course, in turn
    steps = [np.sum(played[i:i + courses], axis=0) for i in range(0, courses * generations, courses)]
    return steps, seconds / sum(int(s.sum()) for s in steps)


def makespan(costs: list[float], workers: int, build: float, task: float) -> float:
    free = [build] * workers
    for cost in costs:
        heapq.heappush(free, heapq.heappop(free) + cost + task)
    return max(free)


def chunk_costs(kind: str, cost: np.ndarray, chunks: int) -> list[float]:
    from gaframe import spread, stretches

    if kind == "consecutive":
        return [float(part.sum()) for part in np.array_split(cost, chunks)]
    if kind == "dealt":
        return [float(cost[j::chunks].sum()) for j in range(chunks)]
    order = spread(len(cost))
    return [float(cost[order[a:b]].sum()) for a, b in stretches(len(cost), chunks)]


def replay(steps: list[np.ndarray], kind: str, workers: int, per_step: float, task: float, build: float,
           fixed: int = 0) -> tuple[float, float, float]:
    """(seconds, perfect split, one worker's seconds) of the recorded generations on ``workers``: ``fixed``
    chunks a worker, or (0) as many as the Dask evaluator chooses."""
    from gaframe_dask.evaluator import FIRST_CHUNKS_PER_WORKER, chunks_for

    chunks = workers * (fixed or FIRST_CHUNKS_PER_WORKER)
    total = perfect = one = 0.0
    for generation, s in enumerate(steps):
        cost = s * per_step
        first = build if generation == 0 else 0.0
        took = makespan(chunk_costs(kind, cost, min(chunks, len(cost))), workers, first, task)
        total += took
        perfect += cost.sum() / workers + first
        one += cost.sum() + first
        if generation >= 1 and not fixed:
            chunks = chunks_for(took, 0.0105, workers, 0.002)
    return total, perfect, one


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--generations", type=int, default=8)
    parser.add_argument("--step-us", type=float, default=40.0, help="a step's cost")
    parser.add_argument("--task-ms", type=float, default=3.0, help="a task's cost on its worker")
    parser.add_argument("--build", type=float, default=0.5, help="seconds a worker's first task builds the game")
    args = parser.parse_args(argv)
    steps, measured = recorded_steps(args.generations)
    costs = {"per_step": args.step_us / 1e6, "task": args.task_ms / 1e3, "build": args.build}
    print(f"{len(steps)} generations, {sum(int(s.sum()) for s in steps):,} steps, {measured * 1e6:.1f} us a step "
          f"in this serial run; replayed at {args.step_us:g} us a step, {args.task_ms:g} ms a task\n")
    print("| workers | chunks filled | seconds | perfect split | loss | speedup over 1 worker |\n"
          "| --- | --- | --- | --- | --- | --- |")
    for workers in (2, 4, 8):
        for kind in ("consecutive", "dealt", "spread, largest first"):
            total, perfect, one = replay(steps, kind, workers, **costs)
            print(f"| {workers} | {kind} | {total:.2f} | {perfect:.2f} | {100 * (total / perfect - 1):.1f}% | "
                  f"{one / total:.2f}x |")
            if workers == 2:
                print(f"RESULT balance_loss_2_workers_{kind.replace(', ', '_').replace(' ', '_')}="
                      f"{100 * (total / perfect - 1):.2f}", flush=True)
    # the kernel's processes evaluator: 2 consecutive chunks a worker, handed to the pool's free workers in order
    print("\n| workers | 2 chunks a worker (the processes evaluator's default) | seconds | perfect split | loss |\n"
          "| --- | --- | --- | --- | --- |")
    for workers in (2, 4):
        for kind in ("consecutive", "spread, largest first"):
            total, perfect, _ = replay(steps, kind, workers, **costs, fixed=2)
            print(f"| {workers} | {kind} | {total:.2f} | {perfect:.2f} | {100 * (total / perfect - 1):.1f}% |")


if __name__ == "__main__":
    main()
