"""MiniGrid LavaGapS5 and DoorKey-5x5: can a table solve them at all, does the GA find one, and what the
tree batch path (gaframe_gymnasium/tree.py) saves.

1. **Can a table solve every layout?** A table is a reactive policy: one action per perception code. For
   each perception (``minigrid-cells`` with its options), a depth-first search over the actions of the codes
   the episodes meet, on every distinct layout (the starts of seeds 0-1999), says whether one table reaches
   the goal in all of them (and how many codes it sets), or that none does.
2. **Does the GA find one?** ``gaframe run`` with each task's recipe, seeds 1-N: the training fitness, the
   elitist's success over 1,000 fresh episodes (seeds 10000-10999, played through ``gaframe.load_policy``
   on ``gymnasium.make``), and the seconds. "Random tables" is the same command stopped after its first
   generation (the best of 100 random tables), played the same way.
3. **The tree path against the reference path**: the same run (``--generations 20``) with ``--rollout
   batch`` and ``--rollout reference``: seconds each, and whether their history.csv is the same.

    .venv/bin/python benchmarks/minigrid_tables.py [--seeds 10] [--skip-speed]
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
COMMON = ["--env", "gym", "--perception", "minigrid-cells", "--fitness", "success", "--evaluator", "serial",
          "--episodes", "8", "--generations", "500", "--quiet"]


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
    import gymnasium
    import minigrid  # noqa: F401

    import gaframe

    policy = gaframe.load_policy(run)
    env = gymnasium.make(env_id)
    won = 0
    for seed in range(10000, 10000 + episodes):
        observation, _ = env.reset(seed=seed)
        policy.reset()
        while True:
            observation, reward, terminated, truncated, _ = env.step(policy(observation))
            if terminated or truncated:
                won += reward > 0
                break
    return won / episodes


def gaframe_run(args: list[str], out: Path) -> tuple[dict, float]:
    command = [str(Path(sys.executable).with_name("gaframe")), "run", *args, "--out", str(out)]
    start = time.perf_counter()
    subprocess.run(command, check=True, capture_output=True)
    return json.loads((out / "result.json").read_text()), time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--skip-speed", action="store_true")
    args = parser.parse_args()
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
        rates, fits, seconds = [], [], []
        for seed in range(1, args.seeds + 1):
            result, took = gaframe_run([*base, "--seed", str(seed)], work / f"{env_id}-{seed}")
            rates.append(success(work / f"{env_id}-{seed}", env_id))
            fits.append(result["best_fitness"])
            seconds.append(took)
        random_rates = []
        for seed in range(1, 4):
            gaframe_run([*base, "--seed", str(seed), "--generations", "1"], work / f"{env_id}-random-{seed}")
            random_rates.append(success(work / f"{env_id}-random-{seed}", env_id))
        seconds.sort()
        command = "gaframe run " + " ".join(base) + " --seed S"
        print(f"| {env_id} | `{command}` | {sum(r >= 0.99 for r in rates)}/{len(rates)} | "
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
