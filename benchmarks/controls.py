"""The GA's controls: the same evaluation budget spent by random search and by the (1+1) EA.

    python benchmarks/controls.py maze --set series_length=5 --fitness collected --budget 30000

For each of ``--seeds`` seeds, ``--budget`` evaluations (the GA's budget: 3 rounds of 100
generations of 100 tables is 30,000) are spent

- by random search: ``budget`` uniformly random tables (``layout.random``);
- by the (1+1) EA: a random parent, then ``budget - 1`` times a bit-flip mutant of it at the
  run's rate (0.05, ``gaframe-ga:bitflip``), which replaces the parent when it is at least as
  fit, so the parent drifts across plateaus.

Both play through the task's own evaluation path (the batch path where the game has one).
The (1+1) chains of all seeds step in lockstep, one batch call per step, which is what
makes 30,000 sequential steps affordable; each chain has its own generator
(``SeedSequence([seed, 4])``), so a chain does not depend on the others. ``gaframe run
--engine one-plus-one --population 2`` plays the same EA through the kernel, one step a
generation. Prints a markdown table: runs solved (with the 95% Wilson interval) and the
median evaluations to solve.
"""

from __future__ import annotations

import argparse
import statistics

import numpy as np

from gaframe.runtime.config import RunConfig, parse_sets
from gaframe.runtime.problem import Problem
from gaframe.tools.sweep import seed_range, wilson
from gaframe_ga.operators import BitFlip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("env")
    parser.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE",
                        help="a run setting (series_length=5) or an environment option (course=pillars)")
    parser.add_argument("--fitness", required=True)
    parser.add_argument("--budget", type=int, default=30_000)
    parser.add_argument("--seeds", default="20", help="N (seeds 0..N-1) or FIRST-LAST, as gaframe sweep's")
    parser.add_argument("--mutation-rate", type=float, default=0.05)
    args = parser.parse_args()
    fields = {k: int(v) for k, _, v in (s.partition("=") for s in args.sets) if k in RunConfig.field_names()}
    options = parse_sets([s for s in args.sets if s.partition("=")[0] not in fields])
    config = RunConfig(env=args.env, fitness=args.fitness, seed=0, **fields).with_options(options).resolved()
    task = Problem.of(config).build()
    layout, target, seeds = task.layout, config.target, seed_range(args.seeds)

    random_found = []
    for seed in seeds:
        rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence([seed, 5])))
        found = None
        for start in range(0, args.budget, 1000):
            fitness = task.evaluate(layout.random(min(1000, args.budget - start), rng), 0)
            hit = np.flatnonzero(fitness >= target)
            if hit.size:
                found = start + int(hit[0]) + 1
                break
        random_found.append(found)

    mutate = BitFlip()
    rngs = [np.random.Generator(np.random.PCG64(np.random.SeedSequence([seed, 4]))) for seed in seeds]
    parents = np.stack([layout.random(1, rng)[0] for rng in rngs])
    best = task.evaluate(parents, 0)
    ea_found: list[int | None] = [1 if b >= target else None for b in best]
    for step in range(2, args.budget + 1):
        live = [i for i in range(len(rngs)) if ea_found[i] is None]
        if not live:
            break
        children = np.stack([mutate(parents[i][None, :].copy(), args.mutation_rate, rngs[i], layout)[0] for i in live])
        fitness = task.evaluate(children, 0)
        for j, i in enumerate(live):
            if fitness[j] >= best[i]:
                parents[i], best[i] = children[j], fitness[j]
                if best[i] >= target:
                    ea_found[i] = step

    print(f"| search ({args.budget:,} evaluations a seed) | solved (95% interval) | median evaluations to solve "
          f"| median best fitness |")
    print("| --- | --- | --- | --- |")
    n = len(rngs)
    for name, found, bests in (("random search", random_found, None), ("(1+1) EA, bit-flip 0.05", ea_found, best)):
        solved = [f for f in found if f is not None]
        low, high = wilson(len(solved), n)
        median = f"{statistics.median(solved):g}" if solved else "-"
        best_text = f"{float(np.median(bests)):g}" if bests is not None else "-"
        print(f"| {name} | {len(solved)}/{n} ({low:.2f}-{high:.2f}) | {median} | {best_text} |")


if __name__ == "__main__":
    main()
