"""What the kernel's checks on plugin values cost on the built-in fast paths.

For each built-in game, one generation's evaluation of 100 random genomes on its batch
path, as a run does it (``Task.evaluate``: decode, ``rollout_batch`` per scenario and
episode, ``check_episodes``, fitness, ``check_fitness``, combine) against the same work
with the checks left out (the peer, in the same process, interleaved). And one engine
``tell`` at 8192 bits with the selection, crossover and mutation wrapped in
``gaframe.contract.Checked`` as a run wraps them, against the bare operators. And the
reference path (``gaframe.rollout``, one episode at a time, checking every step) against
gaframe 0.1's unchecked loop, on the maze, whose steps are cheapest. Median of
``--rounds`` rounds. Prints a table, then ``RESULT check_overhead_max_pct=<worst fast-path case>`` (the batch-path rows).

    .venv/bin/python benchmarks/checks.py [--rounds 31]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from gaframe import EngineSetup, TableLayout
from gaframe.config import RunConfig
from gaframe.contract import Checked
from gaframe.evaluation import Problem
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


def engine(checked: bool) -> GenerationalGA:
    layout = TableLayout(12, 2, 1)  # 8192 bits, the platformer's table
    ops = {"selection": Tournament(3), "crossover": OnePoint(), "mutation": BitFlip()}
    if checked:
        ops = {k: Checked(v, k, k) for k, v in ops.items()}
    return GenerationalGA(EngineSetup(layout=layout, population=100, crossover_rate=0.9, mutation_rate=0.05,
                                      elitism=1, rng=np.random.default_rng(0), **ops))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=31)
    args = parser.parse_args()
    rows = []
    for game in GAMES:
        task = Problem.of(RunConfig(env=game, evaluator="serial", seed=0).resolved()).build()
        assert task.fast, f"{game}: the batch path is not in use"
        genomes = task.layout.random(100, np.random.default_rng(1))
        assert np.array_equal(task.evaluate(genomes, 3), unchecked(task, genomes, 3))  # also compiles
        times = {"checked": [], "unchecked": []}
        for r in range(args.rounds):
            order = (("checked", task.evaluate), ("unchecked", lambda g, s: unchecked(task, g, s)))
            for key, fn in order if r % 2 else order[::-1]:  # alternate which goes first
                times[key].append(timed(fn, genomes, 3))
        rows.append((f"{game} evaluate", *(statistics.median(times[k]) for k in ("checked", "unchecked"))))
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
    rows.append(("maze reference rollout", *(statistics.median(times[k]) for k in ("checked", "unchecked"))))
    fitness = np.random.default_rng(2).random(100)
    times = {"checked": [], "unchecked": []}
    engines = {"checked": engine(True), "unchecked": engine(False)}
    for r in range(args.rounds * 10):
        for key in ("checked", "unchecked") if r % 2 else ("unchecked", "checked"):
            times[key].append(timed(engines[key].tell, fitness))
    tell = {k: statistics.median(times[k]) for k in ("checked", "unchecked")}
    rows.append(("engine tell, 8192 bits", tell["checked"], tell["unchecked"]))
    platformer = next(r for r in rows if r[0] == "platformer evaluate")
    # a whole platformer generation: evaluate + tell (+ the check of ask()'s population)
    population = engines["checked"].ask()
    from gaframe.contract import check_genomes

    ask = statistics.median(timed(check_genomes, population, 100, population.shape[1]) for _ in range(200))
    rows.append(("platformer generation", platformer[1] + tell["checked"] + ask, platformer[2] + tell["unchecked"]))
    print(f"{'work':<24} {'checked ms':>11} {'unchecked ms':>13} {'overhead':>9}   (medians; alternating order)")
    worst = -100.0
    for name, checked, bare in rows:
        pct = 100 * (checked / bare - 1)
        if name.endswith(("evaluate", "generation")):  # the built-in fast paths the goal is about
            worst = max(worst, pct)
        print(f"{name:<24} {1000 * checked:>11.3f} {1000 * bare:>13.3f} {pct:>8.2f}%")
    print(f"RESULT check_overhead_max_pct={worst:.2f}")


if __name__ == "__main__":
    main()
