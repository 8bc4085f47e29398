"""What the built-in games' elitists use: entries used and essential, and the platformer's move-back entries.

Runs every setting below with seeds 0..N-1 (``gaframe run`` in its own process, the
paper's parameters: population 100, at most 100 generations), then explains each
elitist with ``gaframe.explain`` (the ablation of ``gaframe explain``) and prints the
tables of ``docs/explain.md`` as Markdown. Finished runs under ``--out`` are reused, an
unfinished one is resumed, so an interrupted measurement picks up where it stopped.

    .venv/bin/python benchmarks/explain_games.py --out sweeps/explain --seeds 20 --jobs 2 [--table entries]

``--table entries`` prints only the first table, ``--table move-back`` only the
platformer's (give ``--games platformer`` to play no other game's runs for it);
``--example`` prints only ``gaframe explain`` of the walls level's seed 1.
``docs/explain.md`` holds one output block of each, which ``python docs/tables.py
docs/explain.md`` rewrites.
"""

from __future__ import annotations

import argparse
import collections
import json
import statistics
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

GAFRAME = str(Path(sys.executable).with_name("gaframe"))

#: (game, label, gaframe run arguments). The first fitness of each game is its default;
#: the paper's own fitness is beside every shaped one.
SETTINGS = [
    ("vehicle", "course oval, progress", ["--set", "course=oval", "--fitness", "progress"]),
    ("vehicle", "course oval, paper", ["--set", "course=oval", "--fitness", "paper"]),
    ("vehicle", "course pillars, progress", ["--set", "course=pillars", "--fitness", "progress"]),
    ("vehicle", "course pillars, paper", ["--set", "course=pillars", "--fitness", "paper"]),
    ("platformer", "level default, paper-progress", ["--set", "level=default", "--fitness", "paper-progress"]),
    ("platformer", "level walls, paper-progress", ["--set", "level=walls", "--fitness", "paper-progress"]),
    ("platformer", "level gauntlet, paper-progress", ["--set", "level=gauntlet", "--fitness", "paper-progress"]),
    ("maze", "map default, m=4, items", ["--set", "map=default", "-m", "4", "--fitness", "items"]),
    ("maze", "map default, m=4, collected", ["--set", "map=default", "-m", "4", "--fitness", "collected"]),
    ("maze", "map default, m=5, items", ["--set", "map=default", "-m", "5", "--fitness", "items"]),
    ("maze", "map default, m=5, collected", ["--set", "map=default", "-m", "5", "--fitness", "collected"]),
]

PAPER = {"paper", "paper-progress", "collected"}

#: The setting of docs/explain.md's example (its seed 1).
EXAMPLE = "level walls, paper-progress"


def folder(label: str) -> str:
    return label.replace(", ", "-").replace(" ", "_").replace("=", "")


def ensure(game: str, args: list[str], path: Path, seed: int) -> None:
    """The run at ``path``: played, resumed, or (finished) left as it is."""
    if (path / "result.json").exists():
        return
    if (path / "config.toml").exists():
        command = [GAFRAME, "resume", str(path), "--quiet"]
    else:
        command = [GAFRAME, "run", "--env", game, *args, "--seed", str(seed), "--out", str(path), "--quiet"]
    done = subprocess.run(command, capture_output=True, text=True)
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(command)}: {done.stderr.strip()}")


def moves_back(actions: list[str]) -> bool:
    return any("left" in a for a in actions)


def span(values: list[int]) -> str:
    return f"{statistics.median(values):g} ({min(values)}-{max(values)})" if values else "-"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True, type=Path, help="folder of the runs (reused when it exists)")
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--jobs", type=int, default=2, help="runs at once")
    parser.add_argument("--games", default="vehicle,platformer,maze")
    parser.add_argument("--table", choices=("both", "entries", "move-back"), default="both")
    parser.add_argument("--example", action="store_true",
                        help="only print gaframe explain of the walls level's seed 1 (docs/explain.md's example)")
    opts = parser.parse_args()
    if opts.example:
        from gaframe.tools.explain import explain

        game, label, args = next(x for x in SETTINGS if x[1] == EXAMPLE)
        path = opts.out / game / folder(label) / "seed-1"
        ensure(game, args, path, 1)
        print(explain(path).text())
        return
    games = opts.games.split(",")
    plan = [(game, label, args, opts.out / game / folder(label) / f"seed-{seed}", seed)
            for game, label, args in SETTINGS if game in games for seed in range(opts.seeds)]
    with ThreadPoolExecutor(opts.jobs) as pool:
        for i, _ in enumerate(pool.map(lambda p: ensure(p[0], p[2], p[3], p[4]), plan), 1):
            print(f"\rruns {i}/{len(plan)}", end="", file=sys.stderr, flush=True)
    print(file=sys.stderr)

    from gaframe.tools.explain import explain

    rows = collections.defaultdict(list)
    for i, (game, label, _, path, _) in enumerate(plan, 1):
        print(f"\rexplained {i}/{len(plan)}", end="", file=sys.stderr, flush=True)
        result = json.loads((path / "result.json").read_text())
        rows[(game, label)].append((result, explain(path)))
    print(file=sys.stderr)

    if opts.table != "move-back":
        entries_table(rows)
    if opts.table != "entries":
        if opts.table == "both":
            print()
        move_back_table(rows)


def entries_table(rows: dict) -> None:
    from gaframe.tools.sweep import wilson

    print("| game | setting | solved (95% interval) | solved in generation 1 | entries | used: median (range) "
          "| essential: median (range) | essential share of used |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for (game, label), items in rows.items():
        solved = sum(r["solved"] for r, _ in items)
        first = sum(r["solved"] and r["generation_solved"] == 1 for r, _ in items)
        used = [e.used for _, e in items]
        essential = [e.essential for _, e in items]
        share = statistics.median(e.essential / e.used for _, e in items if e.used)
        fitness = label.rsplit(", ", 1)[1]
        mark = " (the paper's)" if fitness in PAPER else " (shaped)"
        low, high = wilson(solved, len(items))
        print(f"| {game} | {label}{mark} | {solved}/{len(items)} ({low:.2f}-{high:.2f}) | {first}/{len(items)} | "
              f"{items[0][1].layout.entries} | {span(used)} | {span(essential)} | {share:.0%} |")



def move_back_table(rows: dict) -> None:
    platformer = [(label, items) for (game, label), items in rows.items() if game == "platformer"]
    if not platformer:
        return
    print("| level | elitists (solved) | use a move-back entry | depend on one | move back, then jump "
          "| the perceptions of the move-back entries they depend on (elitists) |")
    print("| --- | --- | --- | --- | --- | --- |")
    for label, items in platformer:
        using = depending = jumping = 0
        triggers: collections.Counter[str] = collections.Counter()
        for _, e in items:
            back = [x for x in e.entries if moves_back(x.actions)]
            using += bool(back)
            depending += any(x.essential for x in back)
            triggers.update({x.perception for x in back if x.essential})
            jumping += back_then_jump(e.run)
        solved = sum(r["solved"] for r, _ in items)
        listed = "; ".join(f"{p} ({n})" for p, n in triggers.most_common(4))
        more = f"; {len(triggers) - 4} more" if len(triggers) > 4 else ""
        print(f"| {label.split(',')[0].removeprefix('level ')} | {len(items)} ({solved}) | {using} | {depending} | "
              f"{jumping} | {listed or '-'}{more} |")


def back_then_jump(path: str) -> bool:
    """Whether the elitist's episodes hold a move-back step directly followed by a jump (m = 1: a step decides)."""
    from gaframe.tools.explain import open_elitist, played

    elitist = open_elitist(path)
    names = list(elitist.task.codec.names)
    table = elitist.task.layout.decode(elitist.genome)
    episodes, _ = played(elitist.task, elitist.genome, elitist.seed)
    for episode in episodes:
        steps = [names[table[t["code"]][0]] for t in episode.trace if "code" in t]
        if any("left" in a and "jump" in b for a, b in zip(steps, steps[1:])):
            return True
    return False


if __name__ == "__main__":
    main()
