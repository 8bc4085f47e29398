"""Tabular Q-learning on gymnasium.make("gaframe/Maze-v0", observation="code") against the GA.

The RL side is a plain Gymnasium loop on the exported maze, seeing what the GA's table
sees: the 4-bit perception code (Discrete(16)). Two learners:

- ``Q, m=1``: one move per decision, Q[code, move] (16 x 4), one-step Q-learning.
- ``Q, m=4``: the GA's own table shape: per decision an action series of 4 moves,
  Q[code, series] (16 x 256), SMDP Q-learning over the series (the game's
  ``info["interrupt"]`` ends a series early, as in the kernel's rollout); the
  discount is applied per move.

Both use the game's reward (1 per item collected), epsilon-greedy exploration (epsilon
0.1), step size 0.5, discount 0.95 and Q initialised to 0 (epsilon 0.3, or optimistic
Q = 1 with discount 0.99, did no better in a probe of 3 seeds x 1500 episodes).
After every 10th training episode the greedy table plays one episode (not counted); the
maze is solved when it collects every item. Episodes-to-solve counts the training
episodes; a seed that has not solved after ``--budget`` episodes is reported as not
solved, with the best share of the items its greedy table collected.

The GA side is ``gaframe.evolve("maze", series_length=m)`` with the paper's parameters
(population 100, up to 100 generations); evaluations-to-solve is ``result.evaluations``
when the elitist first collects every item: one evaluation is one episode of the maze
(deterministic, one map). Run: ``.venv/bin/python benchmarks/maze_qlearning.py``
(``--seeds 10 --budget 3000 --map default --series 5,4,1``); it prints the markdown table of
docs/gymnasium-export.md.
"""

from __future__ import annotations

import argparse
import itertools
import statistics
import sys
import time


import gymnasium
import numpy as np

import gaframe
import gaframe_gymnasium  # noqa: F401 - registers gaframe/Maze-v0


EPSILON, ALPHA, GAMMA, Q0, CHECK = 0.1, 0.5, 0.95, 0.0, 10


def play(env, q, series, rng, epsilon, alpha, gamma, learn=True):
    """One episode; returns the items collected. ``series[a]`` is the moves of action a."""
    s, info = env.reset(seed=0)
    done = False
    while not done:
        if learn and rng.random() < epsilon:
            a = int(rng.integers(len(series)))
        else:
            best = np.flatnonzero(q[s] == q[s].max())
            a = int(best[0] if not learn else rng.choice(best))
        ret, discount = 0.0, 1.0
        for move in series[a]:
            s2, reward, terminated, truncated, info = env.step(move)
            ret += discount * reward
            discount *= gamma
            done = terminated or truncated
            if done or info["interrupt"]:
                break
        if learn:
            target = ret + (0.0 if terminated else discount * q[s2].max())
            q[s, a] += alpha * (target - q[s, a])
        s = s2
    return info["collected"], info["items"]


def q_learning(seed, m, budget, map_name, epsilon=EPSILON, alpha=ALPHA, gamma=GAMMA, q0=Q0, check=CHECK):
    env = gymnasium.make("gaframe/Maze-v0", observation="code", map=map_name)
    series = list(itertools.product(range(env.action_space.n), repeat=m))
    q = np.full((env.observation_space.n, len(series)), float(q0))
    rng = np.random.default_rng(seed)
    best = 0.0
    for episode in range(1, budget + 1):
        play(env, q, series, rng, epsilon, alpha, gamma)
        if episode % check == 0:
            collected, items = play(env, q, series, rng, epsilon, alpha, gamma, learn=False)
            best = max(best, collected / items)
            if collected == items:
                return episode, best
    return None, best


def ga(seed, m, map_name):
    result = gaframe.evolve("maze", seed=seed, series_length=m, map=map_name, evaluator="serial")
    return result.evaluations if result.solved else None, result.evaluations, result.elitist.play(
        map=map_name).episodes[0].info["collected"] / result.elitist.play(map=map_name).episodes[0].info["items"]


def summary(values, budget_note, fractions):
    solved = [v for v in values if v is not None]
    share = f"{statistics.mean(fractions):.2f}"
    if not solved:
        return f"0/{len(values)}", "-", "-", budget_note, share
    return (f"{len(solved)}/{len(values)}", f"{statistics.median(solved):.0f}",
            f"{min(solved)}-{max(solved)}", budget_note, share)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--budget", type=int, default=3000, help="training episodes per Q-learning seed")
    parser.add_argument("--map", default="default")
    parser.add_argument("--series", default="5,4,1", help="the series lengths m to compare, e.g. 5,4,1")
    args = parser.parse_args()
    seeds = range(1, args.seeds + 1)
    rows = []
    for m in map(int, args.series.split(",")):
        start = time.perf_counter()
        runs = [ga(seed, m, args.map) for seed in seeds]
        rows.append((f"GA (gaframe), m={m}", "evaluations",
                     *summary([r[0] for r in runs], "100 generations", [r[2] for r in runs]),
                     time.perf_counter() - start))
        print(rows[-1], flush=True)
        start = time.perf_counter()
        runs = [q_learning(seed, m, args.budget, args.map) for seed in seeds]
        rows.append((f"tabular Q-learning, m={m}", "training episodes",
                     *summary([r[0] for r in runs], f"{args.budget} episodes", [r[1] for r in runs]),
                     time.perf_counter() - start))
        print(rows[-1], flush=True)
    print(f"map {args.map}, {args.seeds} seeds each\n")
    print("| learner | counted | solved | median to solve | range | budget | items collected (mean of best) "
          "| seconds (all seeds) |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for name, unit, solved, median, span, cap, share, seconds in rows:
        print(f"| {name} | {unit} | {solved} | {median} | {span} | {cap} | {share} | {seconds:.1f} |")


if __name__ == "__main__":
    main()
