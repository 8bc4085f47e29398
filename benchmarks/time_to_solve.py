"""Time to a solved controller: gaframe's ``Run`` against the same GA written with DEAP.

Per game and seed, the wall time from nothing to the first generation whose elitist reaches
the target (fitness 1.0):

- gaframe: ``Run(config, out=DIR).execute()`` with the defaults a user gets (population 100,
  tournament 3, one-point crossover 0.9, per-bit mutation 0.05, elitism 1, the default
  evaluator), timed from building the ``Run`` to its run directory written, the picture
  (``trajectory.png``) included;
- DEAP: the same generational GA (``tools.selTournament(tournsize=3)``, ``cxOnePoint`` at 0.9,
  ``mutFlipBit(indpb=0.05)`` on every child, the best one copied over, only changed individuals
  re-evaluated as DEAP's own algorithms do) evaluating one individual at a time on the game's
  reference environment (pymunk for the vehicle, the Python rules for the maze and the
  platformer) through ``gaframe.rollout``; nothing written. A DEAP run that has not solved after
  ``--deap-seconds`` stops there, and its time counts as that many seconds (a lower bound: the
  ratio is then at least what is printed).

Games: the vehicle on its default course (read from the plugin) and on pillars, the maze with
m = 5, the platformer on its default level. Both sides run in this one process, interleaved
seed by seed, after one untimed run each (numba's cache loaded, imports done). Prints one row
per game with the median seconds and generations of each and the median of the per-seed
ratios, then, last, ``RESULT time_to_solve_vs_deap=<median per-seed ratio over the vehicle's
seeds>``.

    .venv/bin/python -m pip install -e ".[bench]"   # DEAP (scripts/setup installs it)
    .venv/bin/python benchmarks/time_to_solve.py [--seeds 10] [--games vehicle,pillars,maze,platformer]
"""

from __future__ import annotations

import argparse
import inspect
import random
import shutil
import statistics
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

TARGET = 1.0


def default_course() -> str:
    """The vehicle's default course, as its plugin declares it (not hard-coded here)."""
    from gaframe.runtime.registry import get_registry

    factory = get_registry().spec("environment", "vehicle").load()
    return str(inspect.signature(factory).parameters["course"].default)


#: name -> (env, env options, series length m); "vehicle" plays the plugin's default course
GAMES: dict[str, tuple[str, dict, int]] = {
    "vehicle": ("vehicle", {}, 1),
    "pillars": ("vehicle", {"course": "pillars"}, 1),
    "maze": ("maze", {}, 5),
    "platformer": ("platformer", {}, 1),
}


def label(name: str, course: str) -> str:
    return {"vehicle": f"vehicle {course} (default)", "pillars": "vehicle pillars", "maze": "maze m=5",
            "platformer": "platformer default"}[name]


def run_gaframe(env: str, options: dict, m: int, seed: int, out: Path) -> tuple[float, int | None]:
    from gaframe.runtime.config import RunConfig
    from gaframe.runtime.run import Run

    start = time.perf_counter()
    config = RunConfig(env=env, series_length=m, seed=seed, target=TARGET, options={"env": options} if options else {})
    result = Run(config, out=out).execute()
    seconds = time.perf_counter() - start
    assert (out / "trajectory.png").exists() and (out / "result.json").exists()
    return seconds, result.generation_solved


def run_deap(env: str, options: dict, m: int, seed: int, limit: float, generations: int) -> tuple[float, int | None]:
    """The same generational GA in DEAP; the game played one individual at a time, reference path."""
    from deap import base, creator, tools
    from gaframe.runtime.config import RunConfig
    from gaframe.runtime.problem import Problem

    start = time.perf_counter()
    config = RunConfig(env=env, series_length=m, seed=seed, rollout="reference",
                       options={"env": options} if options else {}).resolved()
    task = Problem.of(config).build()
    assert task.path == "reference"
    bits = task.layout.genome_length
    if not hasattr(creator, "TTSFitness"):
        creator.create("TTSFitness", base.Fitness, weights=(1.0,))
        creator.create("TTSIndividual", list, fitness=creator.TTSFitness)
    rnd = random.Random(seed)
    random.seed(seed)  # DEAP's operators draw from the random module
    toolbox = base.Toolbox()
    toolbox.register("individual", tools.initRepeat, creator.TTSIndividual, lambda: rnd.randint(0, 1), bits)
    toolbox.register("population", tools.initRepeat, list, toolbox.individual)
    # one episode seed per generation, as gaframe's evaluation uses (these games are deterministic)
    toolbox.register("evaluate", lambda ind, s: (float(task.evaluate(np.array(ind, dtype=np.uint8)[None], s)[0]),))
    toolbox.register("mate", tools.cxOnePoint)
    toolbox.register("mutate", tools.mutFlipBit, indpb=0.05)
    toolbox.register("select", tools.selTournament, tournsize=3)
    pop = toolbox.population(n=100)
    for generation in range(generations):
        for ind in pop:
            if not ind.fitness.valid:
                ind.fitness.values = toolbox.evaluate(ind, generation)
        best = tools.selBest(pop, 1)[0]
        if best.fitness.values[0] >= TARGET:
            return time.perf_counter() - start, generation + 1
        if time.perf_counter() - start > limit:
            return time.perf_counter() - start, None
        offspring = [toolbox.clone(ind) for ind in toolbox.select(pop, len(pop) - 1)]
        for a, b in zip(offspring[::2], offspring[1::2]):
            if random.random() < 0.9:
                toolbox.mate(a, b)
                del a.fitness.values, b.fitness.values
        for ind in offspring:
            before = list(ind)
            toolbox.mutate(ind)
            if ind != before:
                del ind.fitness.values
        pop = [toolbox.clone(best)] + offspring
    return time.perf_counter() - start, None


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--games", default="vehicle,pillars,maze,platformer")
    parser.add_argument("--deap-seconds", type=float, default=60.0, help="stop a DEAP run unsolved after this")
    args = parser.parse_args()
    warnings.simplefilter("ignore")
    table, course = GAMES, default_course()
    chosen = args.games.split(",")
    folder = Path(tempfile.mkdtemp(prefix="time_to_solve-"))
    rows = {}
    try:
        for name in chosen:
            env, options, m = table[name]
            run_gaframe(env, options, m, 99, folder / f"{name}-warm")  # imports, numba's cache
            run_deap(env, options, m, 99, 1.0, 1)
            g_times, g_gens, d_times, d_gens, ratios, censored = [], [], [], [], [], 0
            for seed in range(args.seeds):
                gs, gg = run_gaframe(env, options, m, seed, folder / f"{name}-{seed}")
                ds, dg = run_deap(env, options, m, seed, args.deap_seconds, 100)
                censored += dg is None
                g_times.append(gs)
                g_gens.append(gg)
                d_times.append(ds)
                d_gens.append(dg)
                ratios.append(ds / gs)
                print(f"  {name} seed {seed}: gaframe {gs:.3f} s (generation {gg}), "
                      f"DEAP {ds:.2f} s (generation {dg})", flush=True)
            rows[name] = (g_times, g_gens, d_times, d_gens, ratios, censored)
    finally:
        shutil.rmtree(folder, ignore_errors=True)

    def med_gen(gens):
        solved = [g for g in gens if g is not None]
        return f"{statistics.median(solved):g}" if solved else "-"

    print(f"\n{'game':<28} {'gaframe s':>10} {'gens':>5} {'DEAP s':>8} {'gens':>5} {'ratio':>7} "
          f"{'unsolved g/D':>13}   (medians over {args.seeds} seeds)")
    for name, (gt, gg, dt, dg, ratios, censored) in rows.items():
        print(f"{label(name, course):<28} {statistics.median(gt):>10.3f} {med_gen(gg):>5} "
              f"{statistics.median(dt):>8.2f} {med_gen(dg):>5} {statistics.median(ratios):>6.1f}x "
              f"{sum(g is None for g in gg):>6}/{censored}")
    vehicle = [r for name in ("vehicle", "pillars") if name in rows for r in rows[name][4]]
    if vehicle:
        print(f"RESULT time_to_solve_vs_deap={statistics.median(vehicle):.1f}")


if __name__ == "__main__":
    main()
