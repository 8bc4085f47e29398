"""PPO and DQN from stable-baselines3 on gymnasium.make("gaframe/Maze-v0", observation="code").

The deep-RL counterpart of ``benchmarks/maze_qlearning.py``: the same exported maze, the
same 4-bit perception code as observation (one-hot encoded by stable-baselines3), one
move per action (``m=1``) or an action series of m moves per action (``m=4``: Discrete(256),
``m=5``: Discrete(1024), with ``gaframe_gymnasium.export.ActionSeries``, cut at
``interrupt``). The libraries' default hyperparameters, on the CPU, one thread. After
every 10th finished training episode the deterministic policy plays one episode (not
counted); the maze is solved when it collects every item. Reported: training episodes
to solve, within a budget of ``--steps`` environment steps (agent actions) per seed, and
the best share of items the deterministic policy collected.

stable-baselines3 needs PyTorch; it is not a dependency of gaframe. Here it ran from a
separate venv that sees the project's (``/tmp/sb3venv``: ``pip install torch==2.13.0``
(the CPU build) ``stable-baselines3``, plus a ``.pth`` line ``import site;
site.addsitedir('<repo>/.venv/lib/python3.11/site-packages')``), as
``python benchmarks/maze_sb3.py --seeds 3 --steps 50000 --algorithms PPO --series 1,4``
and the same with ``--algorithms DQN`` in a second process; then both with ``--series 5``.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time


import gymnasium
import torch
from stable_baselines3 import DQN, PPO
from stable_baselines3.common.callbacks import BaseCallback

import gaframe_gymnasium  # noqa: F401 - registers gaframe/Maze-v0
from gaframe_gymnasium.export import ActionSeries


def make(m: int, map_name: str) -> gymnasium.Env:
    env = gymnasium.make("gaframe/Maze-v0", observation="code", map=map_name)
    return ActionSeries(env, m) if m > 1 else env


def greedy(model, env) -> float:
    obs, info = env.reset(seed=0)
    done = False
    while not done:
        action, _ = model.predict(obs, deterministic=True)
        obs, _, terminated, truncated, info = env.step(int(action))
        done = terminated or truncated
    return info["collected"] / info["items"]


class SolveCheck(BaseCallback):
    def __init__(self, env, check: int = 10) -> None:
        super().__init__()
        self.env, self.check, self.episodes, self.best, self.solved_at = env, check, 0, 0.0, None

    def _on_step(self) -> bool:
        for done in self.locals["dones"]:
            if done:
                self.episodes += 1
                if self.episodes % self.check == 0:
                    share = greedy(self.model, self.env)
                    self.best = max(self.best, share)
                    if share == 1.0:
                        self.solved_at = self.episodes
                        return False
        return True


def train(algorithm: str, seed: int, m: int, steps: int, map_name: str) -> tuple[int | None, float, int]:
    cls = {"PPO": PPO, "DQN": DQN}[algorithm]
    model = cls("MlpPolicy", make(m, map_name), seed=seed, verbose=0, device="cpu")
    check = SolveCheck(make(m, map_name))
    model.learn(total_timesteps=steps, callback=check)
    return check.solved_at, check.best, check.episodes


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--steps", type=int, default=50_000)
    parser.add_argument("--map", default="default")
    parser.add_argument("--algorithms", default="PPO,DQN")
    parser.add_argument("--series", default="5,4,1")
    args = parser.parse_args()
    torch.set_num_threads(1)
    rows = []
    for algorithm in args.algorithms.split(","):
        for m in map(int, args.series.split(",")):
            start = time.perf_counter()
            runs = [train(algorithm, seed, m, args.steps, args.map) for seed in range(1, args.seeds + 1)]
            solved = [r[0] for r in runs if r[0] is not None]
            rows.append((f"{algorithm} (stable-baselines3), m={m}", f"{len(solved)}/{len(runs)}",
                         f"{statistics.median(solved):.0f}" if solved else "-",
                         f"{min(solved)}-{max(solved)}" if solved else "-",
                         f"{args.steps} steps ({max(r[2] for r in runs)} episodes at most)",
                         f"{statistics.mean(r[1] for r in runs):.2f}", time.perf_counter() - start))
            print(rows[-1], flush=True)
    print(f"map {args.map}, {args.seeds} seeds each\n")
    print("| learner | counted | solved | median to solve | range | budget | items collected (mean of best) "
          "| seconds (all seeds) |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for name, solved, median, span, budget, share, seconds in rows:
        print(f"| {name} | training episodes | {solved} | {median} | {span} | {budget} | {share} | {seconds:.1f} |")


if __name__ == "__main__":
    main()
