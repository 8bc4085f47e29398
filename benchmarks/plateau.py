"""Why the GA's population does not cross the maze's 0.75 plateau: what it holds, generation by generation.

    python benchmarks/plateau.py --seeds 20 --generations 100

The maze at m = 5 with the paper's fitness (``collected``), the paper's GA parameters, one
round of ``--generations``, for each seed that has not solved by then: the tables the
search keeps for breeding in each of the last 50 generations (the generational GA's
population; the restricted-tournament engine's members, as ``gaframe-ga`` breeds them),
how many of them are distinct, how many sit at the best fitness, how many of those are
distinct, and how far apart they are (mean Hamming distance of each to the first, in bits
of the genome's length). The engines are the registered ones with the run's defaults
(tournament of 3, one-point crossover 0.9, bit-flip 0.05, elitism 1) and the run's engine
generator (``gaframe.run.engine_rng``), so a seed plays what ``gaframe run`` plays.
Prints a markdown table of medians over the unsolved seeds and those generations.
"""

from __future__ import annotations

import argparse
import statistics

import numpy as np

from gaframe import EngineSetup
from gaframe.runtime.config import RunConfig
from gaframe.runtime.problem import Problem
from gaframe.runtime.seeds import engine_rng
from gaframe_ga.engine import GenerationalGA
from gaframe_ga.operators import BitFlip, OnePoint
from gaframe_ga.replacement import RestrictedTournament
from gaframe_selection.schemes import Tournament

ENGINES = {"generational": GenerationalGA, "restricted-tournament": RestrictedTournament}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--generations", type=int, default=100)
    args = parser.parse_args()
    config = RunConfig(env="maze", fitness="collected", series_length=5, seed=0).resolved()
    task = Problem.of(config).build()
    print("| engine | unsolved seeds | distinct tables | at the best fitness | distinct at the best | "
          f"bits apart at the best (of {task.layout.genome_length}) |")
    print("| --- | --- | --- | --- | --- | --- |")
    for name, factory in ENGINES.items():
        unsolved, rows = 0, []
        for seed in range(args.seeds):
            engine = factory(EngineSetup(
                layout=task.layout, population=config.population, selection=Tournament(3), crossover=OnePoint(),
                mutation=BitFlip(), crossover_rate=config.crossover_rate, mutation_rate=config.mutation_rate,
                elitism=config.elitism, rng=engine_rng(seed)))
            seen, solved = [], False
            for generation in range(args.generations):
                population = engine.ask().copy()
                fitness = task.evaluate(population, 0)
                if fitness.max() >= config.target:
                    solved = True
                    break
                engine.tell(fitness)
                # what the next generation is bred from: the GA's told population, the members
                kept, kept_fitness = getattr(engine, "members", None), getattr(engine, "member_fitness", None)
                if kept is None:
                    kept, kept_fitness = population, fitness
                if generation >= args.generations - 50:
                    best = kept[kept_fitness == kept_fitness.max()]
                    distinct_best = np.unique(best, axis=0)
                    seen.append((len(np.unique(kept, axis=0)), len(best), len(distinct_best),
                                 float(np.mean(np.count_nonzero(distinct_best != distinct_best[0], axis=1)))))
            if not solved:
                unsolved += 1
                rows += seen
        if not rows:
            print(f"| {name} | 0/{args.seeds} | - | - | - | - |")
            continue
        med = [statistics.median(r[i] for r in rows) for i in range(4)]
        print(f"| {name} | {unsolved}/{args.seeds} | {med[0]:g} | {med[1]:g} | {med[2]:g} | {med[3]:.0f} |")


if __name__ == "__main__":
    main()
