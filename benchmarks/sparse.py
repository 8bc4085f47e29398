"""The sparse suite: toy-text tasks whose reward is sparse, gaframe against tabular Q-learning, side by side.

Each row is a task with one target, judged on the exact value of the learnt table (the environment's own
transition table, ``gaframe_gymnasium/mdp.py``), never on a lucky episode:

=====================  ==========================================================
CliffWalking-v1        return -13 (the shortest safe path)
FrozenLake8x8-v1       is_slippery=False: reach the goal
FrozenLake-v1          slippery: exact success >= 0.73 (the best stationary table: 0.740)
Taxi-v4                exact mean return over its 300 starts >= 7.0 (the optimum: 7.93)
=====================  ==========================================================

For every task and seed it runs, each as its own command, timed from the command's start to its end (the
interpreter's start, imports and plugin discovery included), one after the other in one sitting:

- ``gaframe``: the task's recipe, ``gaframe run --env gym --set id=ID [RECIPE]`` (``RECIPES``);
- the controls with gaframe's budget: ``--engine generational`` (the paper's GA), ``--engine
  random-sampling`` (fresh random tables: how often luck alone solves it), ``--engine one-plus-one``
  (the (1+1) EA, population 2, the same number of evaluations) and ``--engine novelty`` at about two
  flipped bits a table (the bridge's default before the credit engine);
- ``q-learning``: this file's own tabular Q-learning (``python benchmarks/sparse.py qlearn``):
  epsilon-greedy (0.1), step size ALPHA, discount GAMMA, Q = 0; after every CHECK training episodes its
  greedy table is scored exactly, as gaframe's are, and it stops at the same target.

It reports, per task and method: the seeds that reached the target, the median seconds to the target
(the command's wall seconds from its start to the generation that reached it, read from history.csv: a
run that goes on after it, as a slippery lake's does toward its unreachable fitness 1.0, is not charged
for the rest; a seed that never reaches it counts its whole command), the median evaluations to the
target (gaframe: tables scored; Q-learning: training episodes), the median exact value reached, and the
ratio of gaframe's median seconds to Q-learning's.

    .venv/bin/python benchmarks/sparse.py [--seeds 10] [--tasks cliff,lake8,lake4,taxi] [--methods ...]

The last line is ``RESULT sparse_ratio_<task>=<gaframe seconds / q-learning seconds>`` for each task.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
GAFRAME = str(Path(sys.executable).with_name("gaframe"))

#: task -> (id, make options, target exact value, what the value is, the target as the run's fitness)
TASKS = {
    "cliff": ("CliffWalking-v1", {}, -13.0, "return", 1.0),
    "lake8": ("FrozenLake8x8-v1", {"is_slippery": False}, 1.0, "success", 1.0),
    "lake4": ("FrozenLake-v1", {}, 0.73, "success", 0.73),
    "taxi": ("Taxi-v4", {}, 7.0, "mean return", 1.0),
}
#: the documented recipe of each task (docs/sparse.md): what the command line adds to --set id=ID
RECIPES: dict[str, list[str]] = {
    "cliff": [],
    "lake8": ["--set", "is_slippery=false"],
    "lake4": [],
    "taxi": [],
}
#: the controls, with gaframe's budget (the recipe's generations x population)
CONTROLS = {
    "generational": ["--engine", "generational"],
    "random-sampling": ["--engine", "random-sampling"],
    "one-plus-one": ["--engine", "one-plus-one", "--population", "2"],
    "novelty": ["--engine", "novelty"],  # the bridge's default before the credit engine, at NOVELTY_RATE
}
#: novelty's rate as it was suggested: about two flipped bits a table (2 / the table's bits, at most 0.05)
NOVELTY_RATE = {"cliff": 2 / 128, "lake8": 2 / 128, "lake4": 0.05, "taxi": 2 / 1536}
EPSILON, ALPHA, GAMMA, CHECK = 0.1, 0.5, 0.99, 50
QLEARN_EPISODES = 20_000


# -- Q-learning -------------------------------------------------------------------------------------
def qlearn(task: str, seed: int) -> dict:
    """Tabular Q-learning until its greedy table's exact value reaches the target (or the budget ends)."""
    import gymnasium
    import numpy as np

    from gaframe_gymnasium.bridge import GymEnv
    from gaframe_gymnasium.mdp import KnownMDP

    env_id, options, target, _, _ = TASKS[task]
    bridge = GymEnv(id=env_id, exact="off", **options)  # the bridge's step cap, as gaframe plays it
    env = gymnasium.make(env_id, **options)
    mdp = KnownMDP(env.unwrapped, bridge.cap)
    rng = np.random.default_rng(seed)
    q = np.zeros((mdp.states, mdp.actions))
    best = -np.inf
    for episode in range(1, QLEARN_EPISODES + 1):
        state, _ = env.reset(seed=seed * 1_000_003 + episode)
        for _ in range(bridge.cap):
            row = q[state]
            if rng.random() < EPSILON:
                action = int(rng.integers(mdp.actions))
            else:
                ties = np.flatnonzero(row == row.max())
                action = int(ties[0] if len(ties) == 1 else rng.choice(ties))
            nxt, reward, terminated, truncated, _ = env.step(action)
            future = 0.0 if terminated else GAMMA * q[nxt].max()
            row[action] += ALPHA * (reward + future - row[action])
            state = nxt
            if terminated or truncated:
                break
        if episode % CHECK == 0:
            value = _value(mdp, q.argmax(axis=1), TASKS[task][3])
            best = max(best, value)
            if value >= target - 1e-9:
                return {"solved": True, "evaluations": episode, "value": value}
    return {"solved": False, "evaluations": QLEARN_EPISODES, "value": best}


def _value(mdp, policy, kind: str) -> float:
    played = mdp.play(policy[None, :])
    return float(played["goal"][0] if kind == "success" else played["reward"][0])


# -- gaframe ----------------------------------------------------------------------------------------
def gaframe_command(task: str, method: str, seed: int, out: Path) -> list[str]:
    env_id = TASKS[task][0]
    extra = RECIPES[task] if method == "gaframe" else RECIPES[task] + CONTROLS[method]
    if method == "novelty":
        extra = extra + ["--mutation-rate", f"{NOVELTY_RATE[task]:.6f}"]
    return [GAFRAME, "run", "--env", "gym", "--set", f"id={env_id}", *extra, "--seed", str(seed),
            "--out", str(out), "--quiet"]


def gaframe_value(task: str, out: Path) -> float:
    """The elitist's exact value, as the task states it (return or success), from its table."""
    import numpy as np

    import gaframe
    from gaframe_gymnasium.bridge import GymEnv
    from gaframe_gymnasium.mdp import KnownMDP

    env_id, options, _, kind, _ = TASKS[task]
    policy = gaframe.load_policy(out)
    env = GymEnv(id=env_id, **options)
    mdp = KnownMDP(env.unwrapped, env.cap)
    actions = np.array([int(policy(state)) for state in range(mdp.states)])
    return _value(mdp, actions, kind)


def timed(command: list[str]) -> tuple[float, subprocess.CompletedProcess]:
    """The command's wall seconds, run as a user runs it: with Python's bytecode cache (a shell that sets
    PYTHONDONTWRITEBYTECODE would charge both sides the compiling of every module, every time)."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    began = time.perf_counter()
    done = subprocess.run(command, capture_output=True, text=True, cwd=ROOT, env=env)
    return time.perf_counter() - began, done


def one(task: str, method: str, seed: int, folder: Path) -> dict:
    if method == "q-learning":
        seconds, done = timed([sys.executable, __file__, "qlearn", task, str(seed)])
        if done.returncode:
            raise SystemExit(f"q-learning {task} seed {seed} failed: {done.stderr.strip()[-500:]}")
        return {**json.loads(done.stdout.strip().splitlines()[-1]), "seconds": seconds}
    out = folder / f"{task}-{method}-{seed}"
    seconds, done = timed(gaframe_command(task, method, seed, out))
    if done.returncode:
        raise SystemExit(f"{' '.join(gaframe_command(task, method, seed, out))} failed: {done.stderr.strip()[-500:]}")
    result = json.loads((out / "result.json").read_text())
    # the first generation whose best reached the target (on the exact path the fitness is the exact value):
    # the command's seconds up to then are its whole seconds less the run's seconds after that generation
    rows = list(csv.DictReader(open(out / "history.csv")))
    reached = next((r for r in rows if float(r["best"]) >= TASKS[task][4] - 1e-9), None)
    to_target = seconds - (float(rows[-1]["seconds"]) - float(reached["seconds"])) if reached else seconds
    return {"solved": reached is not None, "evaluations": int(reached["evaluations"]) if reached else
            int(result["evaluations"]), "value": gaframe_value(task, out), "seconds": to_target,
            "command_seconds": seconds, "solved_on": result.get("solved_on"), "run_solved": bool(result["solved"])}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--tasks", default=",".join(TASKS))
    parser.add_argument("--methods", default="gaframe,q-learning," + ",".join(CONTROLS))
    args = parser.parse_args(argv)
    tasks, methods = args.tasks.split(","), args.methods.split(",")
    rows, ratios = [], {}
    with tempfile.TemporaryDirectory() as tmp:
        for task in tasks:
            medians = {}
            for method in methods:
                runs = [one(task, method, seed, Path(tmp)) for seed in range(1, args.seeds + 1)]
                solved = [r for r in runs if r["solved"]]
                seconds = statistics.median(r["seconds"] for r in runs)
                medians[method] = seconds
                evaluations = statistics.median(r["evaluations"] for r in solved) if solved else None
                rows.append((task, method, len(solved), len(runs), seconds, evaluations,
                             statistics.median(r["value"] for r in runs)))
                print(f"{task} {method}: {len(solved)}/{len(runs)} solved, median {seconds:.2f} s", file=sys.stderr,
                      flush=True)
            if "gaframe" in medians and "q-learning" in medians:
                ratios[task] = medians["gaframe"] / medians["q-learning"]
    print("| task | target | method | solved | median s (command) | median evaluations to target | "
          "median exact value | gaframe s / Q-learning s |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for task, method, solved, count, seconds, evaluations, value in rows:
        env_id, options, target, kind, _ = TASKS[task]
        shown = f"{env_id}" + "".join(f" {k}={v}" for k, v in options.items())
        ratio = f"{ratios[task]:.2f}" if method == "gaframe" and task in ratios else ""
        print(f"| {shown} | {kind} >= {target:g} | {method} | {solved}/{count} | {seconds:.2f} | "
              f"{'-' if evaluations is None else f'{evaluations:,.0f}'} | {value:.3f} | {ratio} |")
    for task, ratio in ratios.items():
        print(f"RESULT sparse_ratio_{task}={ratio:.3f}")


if __name__ == "__main__":
    if len(sys.argv) == 4 and sys.argv[1] == "qlearn":
        print(json.dumps(qlearn(sys.argv[2], int(sys.argv[3]))))
    else:
        main()
