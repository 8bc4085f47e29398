"""What the elitists of a walk-against-run sweep do with running, as a Markdown table.

For every setting of the sweep (its ``summary.csv``) and every seed, the run's elitist
plays its level again (``gaframe.open_run(...).elitist.play()``, the recorded episode);
the table gives how many reach the flag, their median ticks to the flag, the median
share of ticks moved at running speed (|dx| = 5), and how many elitists ever move back
at running speed (dx = -5: ``run left`` or ``run left + jump``).

    python plugins/gaframe-platformer/tools/running_use.py sweeps/platformer-running
"""

from __future__ import annotations

import csv
import sys
from pathlib import Path

import numpy as np

from gaframe import open_run
from gaframe_platformer.physics import RUN_SPEED


def main(sweep: Path) -> None:
    with open(sweep / "summary.csv", newline="", encoding="utf-8") as fh:
        settings = [row["setting"] for row in csv.DictReader(fh)]
    print("| setting | reached the flag | median ticks to the flag | median share of ticks running | "
          "elitists backing off at a run |")
    print("| --- | --- | --- | --- | --- |")
    for setting in settings:
        runs = sorted((sweep / setting.replace("/", "_")).glob("seed-*"), key=lambda p: int(p.name[5:]))
        ticks, running, backing = [], [], 0
        for run in runs:
            played = open_run(run).elitist.play()
            episode = played.episodes[0]
            dx = np.diff([t["x"] for t in episode.trace])
            running.append(float(np.mean(np.abs(dx) == RUN_SPEED)))
            backing += bool((dx == -RUN_SPEED).any())
            if played.fitness >= 1.0:
                ticks.append(episode.steps)
        shown = f"{np.median(ticks):g}" if ticks else "-"
        print(f"| {setting} | {len(ticks)}/{len(runs)} | {shown} | {100 * np.median(running):.0f}% | "
              f"{backing}/{len(runs)} |")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        raise SystemExit("usage: running_use.py SWEEP_DIR")
    main(Path(sys.argv[1]))
