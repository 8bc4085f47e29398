"""Regenerate the results tables of the game pages from the sweep commands written beside them.

A table block on a page is::

    <!-- results: begin -->
    ```sh
    gaframe sweep --env vehicle --seeds 20 --vary "course=oval|pillars" ... --out sweeps/vehicle --jobs 2
    ```

    | course | fitness | solved (95% interval) | ... |
    ...
    <!-- results: end -->

This script runs each block's command (``gaframe`` from this interpreter's environment;
the sweep goes to ``--out`` under the current directory, and a sweep directory already
there is finished with ``--resume`` rather than run again), then rewrites the table from
its ``summary.csv``: one column per ``--vary`` key, then runs solved with the 95% Wilson
interval, runs solved in generation 1 (the random initial population), the median
generations and seconds to solve and the median best fitness, and the share of 10,000
random tables that reach the target under that row's own settings (evaluated as the GA
evaluates its population: ``benchmarks/random_tables.py`` prints the same per course and
game). An output block, ``<!-- output: begin -->`` ... ``<!-- output: end -->``, holds a ```sh
command (``python`` is this interpreter, a script path is the repository's; it runs in the
current directory, where its sweeps go) and its printed output (in a ```text fence unless
it is a markdown table), which is rewritten with what the command prints now (the random-table
shares of ``benchmarks/random_tables.py``). Everything outside the blocks is left as it is.

    cd SCRATCH && python /path/to/docs/tables.py                # every page
    python docs/tables.py docs/maze.md                          # one page
    python docs/tables.py --only-output docs/vehicle.md          # only the output blocks (no sweep)
    python docs/tables.py --only-output --match generalization.py docs/maze.md  # only blocks whose command has it
    python docs/tables.py --check                                # only: every block has its command
    python docs/tables.py held-out [DIR]                         # the vehicle's leave-one-out table
    python docs/tables.py rounds DIR                             # a sweep's runs solved by each round
"""

from __future__ import annotations

import argparse
import csv
import re
import shlex
import subprocess
import sys
from pathlib import Path

import numpy as np

DOCS = Path(__file__).resolve().parent
PAGES = ("vehicle.md", "maze.md", "platformer.md")
BLOCK = re.compile(r"(<!-- results: begin -->\n)(.*?)(<!-- results: end -->)", re.S)
OUTPUT = re.compile(r"(<!-- output: begin -->\n)(.*?)(<!-- output: end -->)", re.S)
ROOT = DOCS.parent
COMMAND = re.compile(r"```sh\n(.*?)\n```", re.S)
RANDOM_TABLES = 10_000


def blocks(text: str, pattern: re.Pattern = BLOCK) -> list[tuple[re.Match, str]]:
    """Each table (or output) block and its command (continuation lines joined)."""
    found = []
    for match in pattern.finditer(text):
        command = COMMAND.search(match.group(2))
        found.append((match, command.group(1).replace("\\\n", " ") if command else ""))
    return found


def parse(command: str) -> tuple[list[str], dict[str, list[str]], Path]:
    words = shlex.split(command)
    if words[:2] != ["gaframe", "sweep"]:
        raise SystemExit(f"error: a results block must hold a `gaframe sweep` command, got {command!r}")
    vary: dict[str, list[str]] = {}
    out = None
    for flag, value in zip(words, words[1:]):
        if flag == "--vary":
            key, _, values = value.partition("=")
            vary[key.replace("-", "_")] = values.split("|")
        if flag == "--out":
            out = Path(value)
    if out is None:
        raise SystemExit(f"error: the sweep command names no --out: {command!r}")
    return words, vary, out


def split_setting(label: str, keys: list[str]) -> dict[str, str]:
    """``course=oval,chicane,fitness=paper`` -> by the known keys, so a comma may sit inside a value."""
    if not keys:
        return {}
    pattern = ",".join(f"{re.escape(k)}=(.*)" for k in keys)
    match = re.fullmatch(pattern, label)
    assert match, (label, keys)
    return dict(zip(keys, match.groups()))


def random_share(words: list[str], setting: str) -> float:
    """The share of random tables solving the first run of ``setting`` (the config.toml of its lowest seed:
    seed-0, or the first of ``--seeds FIRST-LAST``)."""
    from gaframe.runtime.config import RunConfig
    from gaframe.runtime.run import Run

    out = Path(words[words.index("--out") + 1])
    runs = sorted((out / setting.replace("/", "_")).glob("seed-*"), key=lambda p: int(p.name[5:]))
    config = RunConfig.from_mapping(RunConfig.load(runs[0] / "config.toml"))
    task = Run(config).task
    rng = np.random.default_rng(0)
    solved = 0
    for i in range(0, RANDOM_TABLES, 1000):
        solved += int((task.evaluate(task.layout.random(1000, rng), i) >= config.target).sum())
    return solved / RANDOM_TABLES


def percent(share: float) -> str:
    return "0" if share == 0 else f"{100 * share:.2g}%" if share < 0.1 else f"{100 * share:.0f}%"


def table(words: list[str], vary: dict[str, list[str]], out: Path) -> str:
    from gaframe.tools.sweep import wilson

    with open(out / "summary.csv", newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    keys = list(vary)
    heads = [k.replace("_", " ") for k in keys] + [
        "solved (95% interval)", "solved in generation 1", "median generations", "median seconds",
        "median best fitness", "random tables solving"]
    lines = ["| " + " | ".join(heads) + " |", "|" + " --- |" * len(heads)]
    for row in rows:
        values = split_setting(row["setting"], keys)
        runs = row["runs"]
        cells = [values[k] for k in keys] + [
            "{}/{} ({:.2f}-{:.2f})".format(row["solved"], runs, *wilson(int(row["solved"]), int(runs))),
            f"{row['solved_gen1']}/{runs}",
            f"{float(row['median_generations']):g}" if row["median_generations"] else "-",
            row["median_seconds"] or "-",
            f"{float(row['median_best_fitness']):g}",
            percent(random_share(words, row["setting"])),
        ]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def regenerate(page: Path, gaframe: str, sweeps: bool = True, only: str = "") -> None:
    """``only``: rewrite just the blocks whose command contains it (every block when empty)."""
    text = page.read_text(encoding="utf-8")
    found = [b for b in blocks(text) if only in b[1]] if sweeps else []
    if not found and not blocks(text, OUTPUT):
        raise SystemExit(f"error: {page} has no results block")
    pieces, last = [], 0
    for match, command in found:
        words, vary, out = parse(command)
        run = [gaframe, *words[1:]]
        if out.exists():
            run.append("--resume")
        print(f"{page.name}: {' '.join(run)}", file=sys.stderr)
        subprocess.run(run, check=True, stdout=subprocess.DEVNULL)
        body = match.group(2)
        fence = COMMAND.search(body)
        new = body[:fence.end()] + "\n\n" + table(words, vary, out)
        pieces += [text[last:match.start(2)], new]
        last = match.end(2)
    pieces.append(text[last:])
    text = "".join(pieces)
    pieces, last = [], 0
    for match, command in blocks(text, OUTPUT):
        if only not in command:
            continue
        words = shlex.split(command)
        if not words:
            raise SystemExit(f"error: {page}: an output block holds no ```sh command")
        if words[0] == "python":
            words[0] = sys.executable
            if len(words) > 1 and (ROOT / words[1]).is_file():
                words[1] = str(ROOT / words[1])  # a script of the repository; it runs here, where sweeps go
        print(f"{page.name}: {command}", file=sys.stderr)
        printed = subprocess.run(words, check=True, capture_output=True, text=True).stdout
        body = match.group(2)
        fence = COMMAND.search(body)
        printed = printed.rstrip("\n") + "\n"
        new = body[:fence.end()] + "\n\n" + (printed if printed.startswith("|") else f"```text\n{printed}```\n")
        pieces += [text[last:match.start(2)], new]
        last = match.end(2)
    pieces.append(text[last:])
    page.write_text("".join(pieces), encoding="utf-8")
    print(f"rewrote {page}", file=sys.stderr)


COURSES = ("oval", "chicane", "pillars", "hairpin")


def held_out(out: Path, seeds: int = 10) -> None:
    """The vehicle's leave-one-out table: train on three courses at once (``aggregate=min``), then
    ``gaframe eval RUN --set course=<the fourth>`` for every seed; printed as markdown."""
    from gaframe.testing import invoke

    trained = {h: ",".join(c for c in COURSES if c != h) for h in COURSES}
    command = ["sweep", "--env", "vehicle", "--seeds", str(seeds), "--vary", "course=" + "|".join(trained.values()),
               "--set", "aggregate=min", "--out", str(out), "--jobs", "2"] + (["--resume"] if out.exists() else [])
    done = invoke(*command)
    if done.code:
        raise SystemExit(done.err.strip())
    with open(out / "summary.csv", newline="", encoding="utf-8") as fh:
        rows = {row["setting"]: row for row in csv.DictReader(fh)}
    print("| held out | trained on | solved the three | fitness on the held-out course | drove its laps |")
    print("| --- | --- | --- | --- | --- |")
    for course, others in trained.items():
        setting = f"course={others}"
        fitness = []
        for seed in range(seeds):
            shown = invoke("eval", out / setting / f"seed-{seed}", "--set", f"course={course}")
            if shown.code:
                raise SystemExit(shown.err.strip())
            first = shown.out.splitlines()[0]  # "course hairpin: fitness 0.2812 in 95 steps"
            fitness.append(float(re.search(r"fitness ([0-9.]+)", first).group(1)))
        spread = "every time" if min(fitness) == max(fitness) else f"({min(fitness):.2g}-{max(fitness):.2g})"
        print(f"| {course} | {others.replace(',', ', ')} | {rows[setting]['solved']}/{seeds} | "
              f"median {np.median(fitness):.2g} {spread} | {sum(f >= 1.0 for f in fitness)}/{seeds} |")


def by_round(out: Path) -> None:
    """How many of a sweep's runs had solved by the end of each learning round (``result.json``'s ``round``):
    one sweep with ``rounds=R`` answers for every count of rounds up to R, a run's first rounds being the
    same whatever it may play after them. Printed as markdown, a row per setting."""
    import json

    settings = sorted(p for p in out.iterdir() if p.is_dir())
    results = {s.name: [json.loads(r.read_text(encoding="utf-8")) for r in sorted(s.glob("seed-*/result.json"))]
               for s in settings}
    rounds = max(max((r["round"] for r in rs), default=1) for rs in results.values())
    print("| setting | runs | " + " | ".join(f"solved within {k} round{'s' * (k > 1)}" for k in range(1, rounds + 1))
          + " |")
    print("| --- | --- |" + " --- |" * rounds)
    for name, rs in results.items():
        solved = [r["round"] for r in rs if r["solved"]]
        print(f"| {name} | {len(rs)} | " + " | ".join(f"{sum(k <= j for k in solved)}" for j in range(1, rounds + 1))
              + " |")


def main() -> None:
    if sys.argv[1:2] == ["held-out"]:
        return held_out(Path(sys.argv[2] if len(sys.argv) > 2 else "sweeps/vehicle-held-out"))
    if sys.argv[1:2] == ["rounds"]:
        return by_round(Path(sys.argv[2]))
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("pages", nargs="*", type=Path, help=f"pages to rewrite [default: {', '.join(PAGES)}]")
    parser.add_argument("--only-output", action="store_true", help="rewrite only the output blocks")
    parser.add_argument("--check", action="store_true", help="only check that every block holds its command")
    parser.add_argument("--match", default="", help="only the blocks whose command contains this text")
    args = parser.parse_args()
    pages = args.pages or [DOCS / p for p in PAGES]
    gaframe = str(Path(sys.executable).with_name("gaframe"))
    for page in pages:
        if args.check:
            text = page.read_text(encoding="utf-8")
            for _, command in blocks(text):
                parse(command)
            for _, command in blocks(text, OUTPUT):
                if not command:
                    raise SystemExit(f"error: {page}: an output block holds no ```sh command")
            continue
        regenerate(page, gaframe, sweeps=not args.only_output, only=args.match)


if __name__ == "__main__":
    main()
