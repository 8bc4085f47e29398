"""Train on some scenarios, score the elitist on held-out ones: the docs' "Generalization" tables.

    python benchmarks/generalization.py maze [--seeds 10]

Runs each split of the game as a ``gaframe sweep`` (printed first; the sweep goes to
``sweeps/generalization-GAME-N`` under the current directory, and one already there is
finished with ``--resume``), then prints one markdown row per setting: the perception and
its table size, the fitness, the training and held-out scenarios, the training runs solved
(with the 95% Wilson interval) and the median (min-max) of the elitists' held-out fitness
(``result.json``'s ``test_fitness``, the mean over the held-out scenarios, scored with the
run's own fitness function).
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
from pathlib import Path

#: Per game: (perceptions with their table entries, fitness functions, [(train, test), ...]).
SPLITS = {
    "maze": ({"item-direction": 16, "item-direction-walls": 256}, ("collected", "items"),
             [("default", "rooms,spiral,generated:0-9"), ("generated:0-4", "generated:100-119")],
             ["--vary", "series_length=5"]),
    "platformer": ({"grid12": 4096}, ("paper-progress", "kept-progress"),
                   [("gauntlet", "default,gaps,walls,generated:0-9"), ("generated:0-4", "generated:100-119")], []),
    "vehicle": ({"range5": 32}, ("paper", "progress"),
                [("pillars", "oval,chicane,hairpin"), ("oval,chicane", "pillars,hairpin")], []),
}


def command(game: str, index: int, train: str, test: str, seeds: int) -> list[str]:
    perceptions, fitness, _, extra = SPLITS[game]
    return ["gaframe", "sweep", "--env", game, "--seeds", str(seeds), "--set", f"train={train}",
            "--set", f"test={test}", "--vary", f"perception={'|'.join(perceptions)}",
            "--vary", f"fitness={'|'.join(fitness)}", *extra,
            "--out", f"sweeps/generalization-{game}-{index}", "--jobs", "2"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("game", choices=sorted(SPLITS))
    parser.add_argument("--seeds", type=int, default=10)
    args = parser.parse_args()
    from gaframe.sweep import wilson

    perceptions, fitness, splits, _ = SPLITS[args.game]
    gaframe = str(Path(sys.executable).with_name("gaframe"))
    rows = ["| perception (entries) | fitness | trained on | held out | training solved (95% interval) "
            "| held-out fitness, median (min-max) |", "| --- | --- | --- | --- | --- | --- |"]
    for index, (train, test) in enumerate(splits, 1):
        words = command(args.game, index, train, test, args.seeds)
        print("$ " + " ".join(w if "|" not in w and "," not in w else f'"{w}"' for w in words), file=sys.stderr)
        out = Path(words[words.index("--out") + 1])
        run = [gaframe, *words[1:]] + (["--resume"] if out.exists() else [])
        subprocess.run(run, check=True, stdout=subprocess.DEVNULL)
        for perception in perceptions:
            for fit in fitness:
                results = [json.loads(p.read_text()) for p in sorted(out.glob(f"*perception={perception},"
                                                                             f"fitness={fit}*/seed-*/result.json"))]
                solved = sum(r["solved"] for r in results)
                low, high = wilson(solved, len(results))
                held = [r["test_fitness"] for r in results]
                rows.append(f"| {perception} ({perceptions[perception]}) | {fit} | {train} | {test} | "
                            f"{solved}/{len(results)} ({low:.2f}-{high:.2f}) | {statistics.median(held):.2f} "
                            f"({min(held):.2f}-{max(held):.2f}) |")
    print("\n".join(rows))


if __name__ == "__main__":
    main()
