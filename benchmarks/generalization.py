"""Train on some scenarios, score the elitist on held-out ones: the docs' "Generalization" tables.

    python benchmarks/generalization.py maze [--seeds 20]

Runs each split of the game as a ``gaframe sweep`` (printed first; the sweep goes to
``sweeps/generalization-GAME-N`` under the current directory, and one already there is
finished with ``--resume``), then prints one markdown row per setting: the perception and
its table size, the fitness, the training and held-out scenarios, the training runs solved
(with the 95% Wilson interval) and the median (min-max) of the elitists' held-out fitness
(``result.json``'s ``test_fitness``, the mean over the held-out scenarios, scored with the
run's own fitness function).

The vehicle's random starts (``start_jitter=1.5`` metres sideways, ``heading_jitter=30``
degrees, drawn from each episode's seed): a run trains on 5 starts a generation
(``--vary episodes=5``; solved means a generation's 5 starts all drove their laps) and its
held-out score is the mean over 20 seed sets it never trained on (``--vary validation=20``, 100
starts). The row "its one start" re-scores the elitists of the first split (trained on the
pillars' fixed start) on those same 100 random starts of each seed, through the batch path.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

JITTER = {"start_jitter": 1.5, "heading_jitter": 30}
RANDOM_STARTS = ["--set", "start_jitter=1.5", "--set", "heading_jitter=30", "--vary", "episodes=5", "--vary",
                 "validation=20"]


@dataclass(frozen=True)
class Split:
    train: str
    test: str
    args: list[str] = field(default_factory=list)  # more sweep arguments (the vehicle's random starts)
    trained: str = ""  # how the table names them; the scenario lists by default
    held: str = ""
    probe: int = 0  # > 0: no sweep of its own; the elitists of split ``probe`` on random starts


#: Per game: (perceptions with their table entries, fitness functions, splits, sweep arguments).
SPLITS = {
    "maze": ({"item-direction": 16, "item-direction-walls": 256}, ("collected", "items"),
             [Split("default", "rooms,spiral,generated:0-9"), Split("generated:0-4", "generated:100-119")],
             ["--vary", "series_length=5"]),
    "platformer": ({"grid12": 4096, "grid14": 16384}, ("paper-progress", "kept-progress"),
                   [Split("gauntlet", "default,gaps,walls,generated:0-9"),
                    Split("generated:0-4", "generated:100-119")], []),
    "vehicle": ({"range5": 32, "range5x2": 1024}, ("paper", "progress"),
                [Split("pillars", "oval,chicane,hairpin"), Split("oval,chicane", "pillars,hairpin"),
                 Split("pillars", "pillars", trained="pillars, its one start",
                       held="pillars, 100 random starts", probe=1),
                 Split("pillars", "pillars", RANDOM_STARTS, trained="pillars, 5 random starts a generation",
                       held="pillars, 100 random starts never trained on")], []),
}


def command(game: str, index: int, split: Split, seeds: int) -> list[str]:
    perceptions, fitness, _, extra = SPLITS[game]
    return ["gaframe", "sweep", "--env", game, "--seeds", str(seeds), "--set", f"train={split.train}",
            "--set", f"test={split.test}", "--vary", f"perception={'|'.join(perceptions)}",
            "--vary", f"fitness={'|'.join(fitness)}", *split.args, *extra,
            "--out", f"sweeps/generalization-{game}-{index}", "--jobs", "2"]


def on_random_starts(run: Path, result: dict) -> float:
    """A run's elitist (trained on the fixed start) on the random starts a random-start run of its seed
    is held out on: ``validation_seed(seed, i)`` for i < 20, 5 episodes each, its own fitness."""
    import numpy as np

    from gaframe.runtime.config import RunConfig
    from gaframe.runtime.problem import Problem
    from gaframe.runtime.seeds import validation_seed

    config = RunConfig.from_mapping(RunConfig.load(run / "config.toml"))
    env = {k: v for k, v in config.options.get("env", {}).items() if k not in ("train", "test")}
    config = config.replace(episodes=5, options={**config.options, "env": {**env, "course": "pillars", **JITTER}})
    task = Problem.of(config.resolved()).build()
    bits = json.loads((run / "elitist.json").read_text(encoding="utf-8"))["bits"]
    genome = np.array([[int(b) for b in bits]], dtype=np.uint8)
    return float(np.mean([task.evaluate(genome, validation_seed(result["seed"], i))[0] for i in range(20)]))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("game", choices=sorted(SPLITS))
    parser.add_argument("--seeds", type=int, default=20)
    args = parser.parse_args()
    from gaframe.tools.sweep import wilson

    perceptions, fitness, splits, _ = SPLITS[args.game]
    gaframe = str(Path(sys.executable).with_name("gaframe"))
    rows = ["| perception (entries) | fitness | trained on | held out | training solved (95% interval) "
            "| held-out fitness, median (min-max) |", "| --- | --- | --- | --- | --- | --- |"]
    for index, split in enumerate(splits, 1):
        words = command(args.game, split.probe or index, split, args.seeds)
        out = Path(words[words.index("--out") + 1])
        if not split.probe:
            print("$ " + " ".join(w if "|" not in w and "," not in w else f'"{w}"' for w in words), file=sys.stderr)
            run = [gaframe, *words[1:]] + (["--resume"] if out.exists() else [])
            subprocess.run(run, check=True, stdout=subprocess.DEVNULL)
        for perception in perceptions:
            for fit in fitness:
                paths = sorted(out.glob(f"*perception={perception},fitness={fit}*/seed-*/result.json"))
                results = [json.loads(p.read_text()) for p in paths]
                solved = sum(r["solved"] for r in results)
                low, high = wilson(solved, len(results))
                held = ([on_random_starts(p.parent, r) for p, r in zip(paths, results)] if split.probe
                        else [r["test_fitness"] for r in results])
                rows.append(f"| {perception} ({perceptions[perception]}) | {fit} | {split.trained or split.train} | "
                            f"{split.held or split.test} | {solved}/{len(results)} ({low:.2f}-{high:.2f}) | "
                            f"{statistics.median(held):.2f} ({min(held):.2f}-{max(held):.2f}) |")
    print("\n".join(rows))


if __name__ == "__main__":
    main()
