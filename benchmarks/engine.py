"""The same OneMax generational GA in gaframe-ga, DEAP and PyGAD, side by side.

Population 100, crossover 0.9 (one-point), per-bit mutation 0.05, tournament
of 3, elitism 1, on genomes of 64, 8192 and 131072 bits. All three run in
one process, interleaved (one run of each library per size per round),
and the median of ``--rounds`` (at least 5) rounds is reported in
generations per second. Last line:
``RESULT engine_vs_deap=<ratio at 8192> engine_vs_pygad=<ratio at 8192>``.

    .venv/bin/python benchmarks/engine.py [--rounds 5]
"""

from __future__ import annotations

import argparse
import random
import statistics
import time
import warnings

import numpy as np

POP, CX, MUT, TOURNAMENT, ELITES = 100, 0.9, 0.05, 3, 1
SIZES = {64: 60, 8192: 10, 131072: 2}  # genome bits -> generations per timed run


def run_gaframe(bits: int, generations: int, seed: int) -> float:
    from gaframe import EngineSetup, TableLayout
    from gaframe_ga.engine import GenerationalGA
    from gaframe_ga.operators import BitFlip, OnePoint
    from gaframe_selection.schemes import Tournament

    layout = TableLayout(n=int(np.log2(bits)), k=1, m=1)
    engine = GenerationalGA(EngineSetup(layout=layout, population=POP, selection=Tournament(TOURNAMENT),
                                        crossover=OnePoint(), mutation=BitFlip(), crossover_rate=CX,
                                        mutation_rate=MUT, elitism=ELITES, rng=np.random.default_rng(seed)))
    start = time.perf_counter()
    for _ in range(generations):
        pop = engine.ask()
        engine.tell(pop.sum(axis=1, dtype=np.int64) / bits)
    return generations / (time.perf_counter() - start)


def run_deap(bits: int, generations: int, seed: int) -> float:
    from deap import base, creator, tools

    if not hasattr(creator, "OneMaxFitness"):
        creator.create("OneMaxFitness", base.Fitness, weights=(1.0,))
        creator.create("OneMaxIndividual", list, fitness=creator.OneMaxFitness)
    rnd = random.Random(seed)
    random.seed(seed)
    toolbox = base.Toolbox()
    toolbox.register("individual", tools.initRepeat, creator.OneMaxIndividual, lambda: rnd.randint(0, 1), bits)
    toolbox.register("population", tools.initRepeat, list, toolbox.individual)
    toolbox.register("evaluate", lambda ind: (sum(ind) / bits,))
    toolbox.register("mate", tools.cxOnePoint)
    toolbox.register("mutate", tools.mutFlipBit, indpb=MUT)
    toolbox.register("select", tools.selTournament, tournsize=TOURNAMENT)
    pop = toolbox.population(n=POP)
    for ind in pop:
        ind.fitness.values = toolbox.evaluate(ind)
    start = time.perf_counter()
    for _ in range(generations):
        elite = tools.selBest(pop, ELITES)
        offspring = list(map(toolbox.clone, toolbox.select(pop, POP - ELITES)))
        for a, b in zip(offspring[::2], offspring[1::2]):
            if random.random() < CX:
                toolbox.mate(a, b)
                del a.fitness.values, b.fitness.values
        for ind in offspring:
            toolbox.mutate(ind)
            del ind.fitness.values
        for ind in offspring:
            ind.fitness.values = toolbox.evaluate(ind)
        pop = list(map(toolbox.clone, elite)) + offspring
    return generations / (time.perf_counter() - start)


def run_pygad(bits: int, generations: int, seed: int) -> float:
    import pygad

    def fitness(ga, solutions, index):
        return np.asarray(solutions).sum(axis=1) / bits

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ga = pygad.GA(num_generations=generations, num_parents_mating=POP, sol_per_pop=POP, num_genes=bits,
                      fitness_func=fitness, fitness_batch_size=POP, gene_type=int, gene_space=[0, 1],
                      init_range_low=0, init_range_high=2, parent_selection_type="tournament",
                      K_tournament=TOURNAMENT, crossover_type="single_point", crossover_probability=CX,
                      mutation_type="random", mutation_probability=MUT, keep_elitism=ELITES, keep_parents=0,
                      random_seed=seed, suppress_warnings=True, save_solutions=False, save_best_solutions=False)
        start = time.perf_counter()
        ga.run()
    return generations / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    if args.rounds < 5:
        parser.error("--rounds must be at least 5 (medians of fewer are noise)")
    libraries = {"gaframe-ga": run_gaframe, "DEAP": run_deap, "PyGAD": run_pygad}
    rates = {(lib, bits): [] for lib in libraries for bits in SIZES}
    for round_ in range(args.rounds):
        for bits, generations in SIZES.items():
            for lib, run in libraries.items():
                rates[(lib, bits)].append(run(bits, generations, seed=round_))
    print(f"{'bits':>7} " + " ".join(f"{lib:>12}" for lib in libraries) + "   vs DEAP   vs PyGAD   (generations/s, median)")
    ratios = {}
    for bits in SIZES:
        med = {lib: statistics.median(rates[(lib, bits)]) for lib in libraries}
        ratios[bits] = (med["gaframe-ga"] / med["DEAP"], med["gaframe-ga"] / med["PyGAD"])
        print(f"{bits:>7} " + " ".join(f"{med[lib]:>12.2f}" for lib in libraries)
              + f"   {ratios[bits][0]:>6.0f}x   {ratios[bits][1]:>6.0f}x")
    print(f"RESULT engine_vs_deap={ratios[8192][0]:.1f} engine_vs_pygad={ratios[8192][1]:.1f}")


if __name__ == "__main__":
    main()
