"""What the kernel's checks on plugin values cost on the built-in fast paths.

For each built-in game: one generation's evaluation of 100 random genomes on its batch
path without the checks (median of ``--rounds``), and what the checks add to it: the
scoring of that evaluation's episodes with ``check_episodes`` and ``Task.score`` (the
fitness under ``np.errstate``, then ``check_fitness``) against the bare fitness call, both
timed over thousands of calls, because a few microseconds drown in the episodes' own
noise when the two are timed end to end. The same for the engine: an 8192-bit ``tell``
against the checks ``gaframe.contract.Checked`` runs on real selection, crossover and
mutation outputs, the check of ``ask()``'s population and the wrapper's own call cost. And the reference path,
one episode at a time with a check at every step, against gaframe 0.1's unchecked loop
on the maze, whose steps are the cheapest (end to end, interleaved, medians).
Prints a table, then ``RESULT check_overhead_max_pct=<worst batch-path case>``.

    .venv/bin/python benchmarks/checks.py [--rounds 31]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from gaframe import EngineSetup, TableLayout
from gaframe.runtime.config import RunConfig
from gaframe.contract.checks import Checked, check_episodes, check_genomes, check_mask, check_mutated, check_parents
from gaframe.runtime.problem import Problem
from gaframe_ga.engine import GenerationalGA
from gaframe_ga.operators import BitFlip, OnePoint
from gaframe_selection.schemes import Tournament

GAMES = {"vehicle": {}, "maze": {}, "platformer": {}}


def unchecked(task, genomes: np.ndarray, seed: int) -> np.ndarray:
    """Task.evaluate without its checks: what a run would cost if it trusted every plugin."""
    tables = task.layout.decode(genomes)
    scores = []
    for s, s_seed in task.seeds(seed):
        env, _, batch = task._on(s)  # the scenario's environment, as Task.episodes picks it
        scores.append(np.asarray(task.fitness(env.rollout_batch(tables, seed=s_seed, **batch)), dtype=float))
    return task.combine(np.stack(scores))


def plain_rollout(env, perception, table, codec, *, seed=None, options=None, max_steps=1_000_000):
    """gaframe 0.1's rollout loop, without the 0.2 checks: the peer of ``gaframe.rollout``."""
    actions = [codec.decode(c) for c in range(1 << codec.k)]
    series = [[actions[c] for c in row] for row in np.asarray(table).tolist()]
    visited = np.zeros(len(series), dtype=bool)
    obs, info = env.reset(seed=seed, options=options)
    steps = 0
    total = 0.0
    terminated = truncated = False
    while not (terminated or truncated) and steps < max_steps:
        s = perception(obs)
        visited[s] = True
        for action in series[s]:
            obs, reward, terminated, truncated, info = env.step(action)
            total += reward
            steps += 1
            if terminated or truncated or info.get("interrupt"):
                break
    return steps


def timed(fn, *args) -> float:
    start = time.perf_counter()
    fn(*args)
    return time.perf_counter() - start


def engine() -> GenerationalGA:
    """The generational GA on the platformer's 8192-bit table, with bare operators."""
    layout = TableLayout(12, 2, 1)
    ops = {"selection": Tournament(3), "crossover": OnePoint(), "mutation": BitFlip()}
    return GenerationalGA(EngineSetup(layout=layout, population=100, crossover_rate=0.9, mutation_rate=0.05,
                                      elitism=1, rng=np.random.default_rng(0), **ops))


def repeat(fn, number: int) -> float:
    """Seconds per call of ``fn``, the best of 5 batches of ``number`` calls (the checks are tiny)."""
    best = float("inf")
    for _ in range(5):
        start = time.perf_counter()
        for _ in range(number):
            fn()
        best = min(best, (time.perf_counter() - start) / number)
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=31)
    args = parser.parse_args()
    rows = []  # (work, seconds of the work unchecked, seconds its checks add)
    for game in GAMES:
        task = Problem.of(RunConfig(env=game, evaluator="serial", seed=0).resolved()).build()
        assert task.fast, f"{game}: the batch path is not in use"
        genomes = task.layout.random(100, np.random.default_rng(1))
        assert np.array_equal(task.evaluate(genomes, 3), unchecked(task, genomes, 3))  # also compiles
        work = statistics.median(timed(unchecked, task, genomes, 3) for _ in range(args.rounds))
        tables = task.layout.decode(genomes)
        episodes = [task._on(s)[0].rollout_batch(tables, seed=seed, **task._on(s)[2]) for s, seed in task.seeds(3)]

        def checked_scoring():
            for e in episodes:
                check_episodes(e, len(tables), task.layout.entries)
                task.score(e)

        def bare_scoring():
            for e in episodes:
                task.fitness(e)

        rows.append((f"{game} evaluate", work, repeat(checked_scoring, 2000) - repeat(bare_scoring, 2000)))
    # the operators a run hands the engine, wrapped in Checked: the checks on their outputs (and on
    # ask()'s population) timed on real outputs, plus the wrapper's own call cost, three calls a generation
    layout = TableLayout(12, 2, 1)
    rng = np.random.default_rng(2)
    fitness, population = rng.random(100), layout.random(100, rng)
    parents = Tournament(3)(fitness, 100, rng)
    mask = OnePoint()(population[:50], population[50:], rng)
    children = population[1:]
    mutants = BitFlip()(children, 0.05, rng, layout)
    outputs = lambda: (check_parents(parents, 100, 100), check_mask(mask, mask.shape),  # noqa: E731
                       check_mutated(mutants, children), check_genomes(population, 100, layout.genome_length))
    noop = lambda *a: None  # noqa: E731
    wrapped = Checked(noop, "crossover", "c")
    wrapped._call = lambda *a: noop(*a)  # the wrapper's dispatch without a check
    wrapper = repeat(lambda: wrapped(1, 2, 3), 20000) - repeat(lambda: noop(1, 2, 3), 20000)
    tell = statistics.median(timed(engine().tell, fitness) for _ in range(args.rounds * 10))
    rows.append(("engine tell, 8192 bits", tell, repeat(outputs, 2000) + 3 * wrapper))
    platformer, tell_row = rows[2], rows[-1]
    rows.append(("platformer generation", platformer[1] + tell_row[1], platformer[2] + tell_row[2]))
    # the reference path, one episode at a time in Python: the per-step checks' worst case (the maze's steps are cheap)
    from gaframe import rollout

    task = Problem.of(RunConfig(env="maze", evaluator="serial", seed=0).resolved()).build()
    tables = task.layout.decode(task.layout.random(20, np.random.default_rng(3)))
    env, perception, codec = task.envs[0], task.perception, task.codec
    plays = {"checked": lambda: [rollout(env, perception, t, codec, seed=1) for t in tables],
             "unchecked": lambda: [plain_rollout(env, perception, t, codec, seed=1) for t in tables]}
    times = {"checked": [], "unchecked": []}
    for r in range(args.rounds):
        for key in ("checked", "unchecked") if r % 2 else ("unchecked", "checked"):
            times[key].append(timed(plays[key]))
    ref = {k: statistics.median(v) for k, v in times.items()}
    rows.append(("maze reference rollout", ref["unchecked"], ref["checked"] - ref["unchecked"]))
    print(f"{'work':<24} {'work ms':>9} {'checks add ms':>14} {'overhead':>9}")
    worst = -100.0
    for name, work, extra in rows:
        pct = 100 * extra / work
        if name.endswith(("evaluate", "generation")):  # the built-in fast paths the goal is about
            worst = max(worst, pct)
        print(f"{name:<24} {1000 * work:>9.3f} {1000 * extra:>14.4f} {pct:>8.2f}%")
    print(f"RESULT check_overhead_max_pct={worst:.2f}")


if __name__ == "__main__":
    main()
