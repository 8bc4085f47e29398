"""MiniGrid LavaGapS5 and DoorKey-5x5: can a table solve them at all, does the GA find one, and what the
tree batch path (gaframe_gymnasium/tree.py) saves.

1. **Can a table solve every layout?** A table is a reactive policy: one action per perception code. For
   each perception (``minigrid-cells`` with its options), a depth-first search over the actions of the codes
   the episodes meet, on every distinct layout (the starts of seeds 0-1999), says whether one table reaches
   the goal in all of them (and how many codes it sets), or that none does.
2. **Does the GA find one?** ``gaframe run`` with each task's recipe (``COMMON``: the shaped fitness
   ``minigrid-progress``; the bridge suggests entry mutation at 0.02 on this path), seeds 1-N: the training fitness, the elitist's success
   over 1,000 fresh episodes (seeds 10000-10999, played through ``gaframe.load_policy`` on
   ``gymnasium.make``), and the seconds; then the same with the paper's fitness (``success``) and with the
   kernel's default mutation (bit flips at 0.05), the controls. "Random tables" is the recipe stopped after
   its first generation (the best of 100 random tables), played the same way.
3. **The tree path against the reference path**: the same run (``--generations 20``) with ``--rollout
   batch`` and ``--rollout reference``: seconds each, and whether their history.csv is the same.

4. ``--qlearning``: instead, the tabular Q-learning a Gymnasium user writes first (``qlearn``), on the same
   tasks and fresh episodes.

    .venv/bin/python benchmarks/minigrid_tables.py [--seeds 10] [--skip-speed]
    .venv/bin/python benchmarks/minigrid_tables.py --qlearning [--seeds 10]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TASKS = {
    "MiniGrid-LavaGapS5-v0": ["--set", "perception.direction=true"],
    "MiniGrid-DoorKey-5x5-v0": ["--set", "perception.objects=true", "--set", "perception.carrying=true"],
}
PERCEPTIONS = {
    "MiniGrid-LavaGapS5-v0": [{}, {"direction": True}],
    "MiniGrid-DoorKey-5x5-v0": [{}, {"carrying": True, "direction": True}, {"objects": True, "carrying": True}],
}
#: The recipe: the shaped fitness and 8 episodes a table; the bridge suggests the mutation on the tree path
#: (each entry redrawn at 0.02). Bit flips at 0.05 and the paper's fitness fail: docs/sparse.md.
COMMON = ["--env", "gym", "--perception", "minigrid-cells", "--fitness", "minigrid-progress", "--evaluator", "serial",
          "--episodes", "8", "--generations", "500", "--quiet"]
#: The controls: the recipe with the paper's fitness, and with the paper's mutation.
CONTROLS = {"the paper's fitness (success)": (["minigrid-progress"], ["success"]),
            "bit flips at 0.05 (the paper's mutation)": (["--quiet"], ["--quiet", "--mutation", "bitflip",
                                                                      "--mutation-rate", "0.05"])}


def feasible(env_id: str, options: dict, starts: int = 2000) -> tuple[int, int | None]:
    """(distinct layouts, codes a table solving all of them sets, or None if no table does)."""
    import gymnasium
    import minigrid  # noqa: F401 - registers the environments

    from gaframe_gymnasium.minigrid import MinigridCells
    from gaframe_gymnasium.tree import state_key

    env = gymnasium.make(env_id)
    perception = MinigridCells(env, **options)
    layouts: dict[tuple, int] = {}
    for seed in range(starts):
        env.reset(seed=seed)
        layouts.setdefault(state_key(env.unwrapped), seed)
    seeds = list(layouts.values())
    actions = (2, 0, 1, 3, 5)  # forward, turn left, turn right, pick up, toggle (drop and done never help)

    def play(policy: dict[int, int], seed: int) -> tuple[str, int]:
        observation, _ = env.reset(seed=seed)
        seen = set()
        while True:
            code = perception(observation)
            if code not in policy:
                return "open", code
            key = state_key(env.unwrapped)
            if key in seen:
                return "loop", 0
            seen.add(key)
            observation, reward, terminated, truncated, _ = env.step(policy[code])
            if terminated or truncated:
                return ("goal" if reward > 0 else "lost"), 0

    def search(policy: dict[int, int]) -> bool:
        for seed in seeds:
            how, code = play(policy, seed)
            if how == "open":
                for action in actions:
                    policy[code] = action
                    if search(policy):
                        return True
                    del policy[code]
                return False
            if how != "goal":
                return False
        return True

    policy: dict[int, int] = {}
    return len(seeds), (len(policy) if search(policy) else None)


def success(run: Path, env_id: str, episodes: int = 1000) -> float:
    """The share of fresh episodes (seeds 10000-) the run's elitist, deployed through ``gaframe.load_policy``
    on ``gymnasium.make``, ends at the goal. A state that comes again is a loop the table never leaves (the
    environment and the table are deterministic): that episode is lost, and not played to its limit."""
    import gymnasium
    import minigrid  # noqa: F401

    import gaframe

    policy = gaframe.load_policy(run)
    return goal_share(gymnasium.make(env_id), policy, range(10000, 10000 + episodes), reset=policy.reset)


def goal_share(env, act, seeds: range, reset=None) -> float:
    """The share of ``seeds`` whose episode, each action ``act(observation)``, ends at the goal; a state that
    comes again is a loop a deterministic policy never leaves: lost, and not played to the step limit."""
    from gaframe_gymnasium.tree import state_key

    won = 0
    for seed in seeds:
        observation, _ = env.reset(seed=seed)
        if reset is not None:
            reset()
        seen = set()
        while True:
            key = state_key(env.unwrapped)
            if key in seen:
                break
            seen.add(key)
            observation, reward, terminated, truncated, _ = env.step(act(observation))
            if terminated or truncated:
                won += reward > 0
                break
    return won / len(seeds)


def varied(args: list[str], change: tuple[list[str], list[str]] | tuple[()]) -> list[str]:
    """``args`` with the words ``change[0]`` (found where they stand) replaced by ``change[1]``."""
    if not change:
        return list(args)
    old, new = change
    at = next(i for i in range(len(args)) if args[i:i + len(old)] == old)
    return [*args[:at], *new, *args[at + len(old):]]


def gaframe_run(args: list[str], out: Path) -> tuple[dict, float]:
    command = [str(Path(sys.executable).with_name("gaframe")), "run", *args, "--out", str(out)]
    start = time.perf_counter()
    subprocess.run(command, check=True, capture_output=True)
    return json.loads((out / "result.json").read_text()), time.perf_counter() - start


def qlearn(env_id: str, seed: int, budget_episodes: int = 5000, check: int = 100,
           epsilon: float = 0.1, alpha: float = 0.5, gamma: float = 0.99) -> tuple[int, float, float]:
    """The tabular Q-learning a Gymnasium user writes first, on MiniGrid's own observation (its 7 x 7 view
    and direction, hashed: in these small rooms that is the state): epsilon-greedy, every ``check``
    episodes its greedy policy plays 100 check episodes (seeds 20000-20099), and it stops when all of them
    reach the goal. Returns (episodes, seconds, success of the greedy policy on the 1,000 fresh episodes)."""
    import gymnasium
    import minigrid  # noqa: F401
    import numpy as np

    env = gymnasium.make(env_id)
    actions = 6  # MiniGrid's seven without "done", which ends nothing in these tasks
    rng = np.random.default_rng(seed)
    q: dict[bytes, np.ndarray] = {}

    def key(observation: dict) -> bytes:
        return observation["image"].tobytes() + bytes([int(observation["direction"])])

    def row(observation: dict) -> np.ndarray:
        k = key(observation)
        if k not in q:
            q[k] = np.zeros(actions)
        return q[k]

    def greedy_success(seeds: range) -> float:
        return goal_share(env, lambda observation: int(np.argmax(row(observation))), seeds)

    start = time.perf_counter()
    for episode in range(1, budget_episodes + 1):
        observation, _ = env.reset(seed=seed * 1_000_003 + episode)
        while True:
            values = row(observation)
            if rng.random() < epsilon:
                action = int(rng.integers(actions))
            else:
                ties = np.flatnonzero(values == values.max())
                action = int(ties[0] if len(ties) == 1 else rng.choice(ties))
            nxt, reward, terminated, truncated, _ = env.step(action)
            future = 0.0 if terminated else gamma * row(nxt).max()
            values[action] += alpha * (reward + future - values[action])
            observation = nxt
            if terminated or truncated:
                break
        if episode % check == 0 and greedy_success(range(20000, 20100)) == 1.0:
            break
    seconds = time.perf_counter() - start
    return episode, seconds, greedy_success(range(10000, 11000))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--skip-speed", action="store_true")
    parser.add_argument("--qlearning", action="store_true", help="only the Q-learning table")
    args = parser.parse_args()
    if args.qlearning:
        print("| environment | Q-learning: seeds learnt (success >= 0.99 on 1,000 fresh episodes) | success per seed "
              "| episodes per seed | s per seed (median) |\n| --- | --- | --- | --- | --- |")
        for env_id in TASKS:
            runs = [qlearn(env_id, seed) for seed in range(1, args.seeds + 1)]
            seconds = sorted(r[1] for r in runs)
            print(f"| {env_id} | {sum(r[2] >= 0.99 for r in runs)}/{len(runs)} | "
                  f"{', '.join(f'{r[2]:.2f}' for r in runs)} | {', '.join(str(r[0]) for r in runs)} | "
                  f"{seconds[len(seconds) // 2]:.1f} |")
        return
    print("## Can one table solve every layout?\n")
    print("| environment | perception options | layouts | a table that solves all |\n| --- | --- | --- | --- |")
    for env_id, variants in PERCEPTIONS.items():
        for options in variants:
            layouts, codes = feasible(env_id, options)
            shown = ", ".join(f"{k}=true" for k in options) or "(none: n = 6)"
            print(f"| {env_id} | {shown} | {layouts} | {'none' if codes is None else f'yes, {codes} codes set'} |")
    work = Path(tempfile.mkdtemp(prefix="gaframe-minigrid-"))
    print("\n## The GA, with each task's recipe\n")
    print("| environment | command | seeds learnt (success >= 0.99 on 1,000 fresh episodes) | success per seed "
          "| training fitness per seed | s per run (median) | best of 100 random tables |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for env_id, extra in TASKS.items():
        base = [*COMMON[:2], "--set", f"id={env_id}", *COMMON[2:], *extra]
        random_rates = []
        for seed in range(1, 4):
            gaframe_run([*base, "--seed", str(seed), "--generations", "1"], work / f"{env_id}-random-{seed}")
            random_rates.append(success(work / f"{env_id}-random-{seed}", env_id))
        for which, (label, change) in enumerate({"the recipe": (), **CONTROLS}.items()):
            command_args = varied(base, change)
            rates, fits, seconds = [], [], []
            for seed in range(1, args.seeds + 1):
                out = work / f"{env_id}-{which}-{seed}"
                result, took = gaframe_run([*command_args, "--seed", str(seed)], out)
                rates.append(success(out, env_id))
                fits.append(result["best_fitness"])
                seconds.append(took)
            seconds.sort()
            command = "gaframe run " + " ".join(command_args) + " --seed S"
            print(f"| {env_id}, {label} | `{command}` | {sum(r >= 0.99 for r in rates)}/{len(rates)} | "
                  f"{', '.join(f'{r:.2f}' for r in rates)} | {', '.join(f'{f:.3g}' for f in fits)} | "
                  f"{seconds[len(seconds) // 2]:.1f} | {', '.join(f'{r:.2f}' for r in random_rates)} (seeds 1-3) |")
    if not args.skip_speed:
        print("\n## The tree batch path against the reference path (the LavaGapS5 recipe, seed 1, 20 generations)\n")
        print("| rollout | seconds |\n| --- | --- |")
        env_id = "MiniGrid-LavaGapS5-v0"
        base = [*COMMON[:2], "--set", f"id={env_id}", *COMMON[2:], *TASKS[env_id], "--seed", "1",
                "--generations", "20"]
        histories = {}
        for rollout in ("batch", "reference"):
            out = work / f"speed-{rollout}"
            _, took = gaframe_run([*base, "--rollout", rollout], out)
            histories[rollout] = [line.split(",")[:5] for line in (out / "history.csv").read_text().splitlines()]
            print(f"| `--rollout {rollout}` | {took:.1f} |")
        print(f"\nThe same history (generation, best, mean, std, evaluations): "
              f"{histories['batch'] == histories['reference']}")


if __name__ == "__main__":
    main()
