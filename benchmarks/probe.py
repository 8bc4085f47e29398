"""What the reference episode after the first generation costs (``Task.probe``: the first 3 steps of
one reference episode with generation 1's best table, so that a perception or codec bug the batch
path never calls stops the run then).

Per game and seed, a run with the defaults a user gets and target 1.0 (what ``time_to_solve.py``
times), its ``Task.probe`` timed inside it; prints per game the median run seconds, the median probe
milliseconds and the median of the per-run shares, then ``RESULT probe_share=<median share over every
run>%``. CartPole through the Gymnasium bridge is the batch path of a bridge run (its vector path).

    .venv/bin/python benchmarks/probe.py [--seeds 10] [--games vehicle,maze,platformer,cartpole]
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import tempfile
import time
from pathlib import Path

GAMES = {"vehicle": {"env": "vehicle"}, "maze": {"env": "maze", "series_length": 5},
         "platformer": {"env": "platformer"},
         "cartpole": {"env": "gym", "options": {"env": {"id": "CartPole-v1"}}, "generations": 30}}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--games", default=",".join(GAMES))
    args = parser.parse_args()

    from gaframe.runtime import problem
    from gaframe.runtime.config import RunConfig
    from gaframe.runtime.run import Run

    spent: list[float] = []
    original = problem.Task.probe

    def timed_probe(self, *a, **k):
        start = time.perf_counter()
        try:
            return original(self, *a, **k)
        finally:
            spent.append(time.perf_counter() - start)

    problem.Task.probe = timed_probe
    work = Path(tempfile.mkdtemp(prefix="gaframe-probe-"))
    shares_all = []
    try:
        print(f"{'game':12s} {'path':>9s} {'run s':>8s} {'probe ms':>9s} {'share':>7s}")
        for game in args.games.split(","):
            mapping = {"target": 1.0, **GAMES[game]}
            Run(RunConfig.from_mapping({**mapping, "seed": 0}, where="benchmark"), out=work / f"warm-{game}").execute()
            runs, probes, shares, paths = [], [], [], set()
            for seed in range(1, args.seeds + 1):
                spent.clear()
                start = time.perf_counter()
                run = Run(RunConfig.from_mapping({**mapping, "seed": seed}, where="benchmark"), out=work / f"{game}-{seed}")
                run.execute()
                took = time.perf_counter() - start
                paths.add(run.task.path)
                runs.append(took)
                probes.append(sum(spent))
                shares.append(100 * sum(spent) / took)
            shares_all.extend(shares)
            print(f"{game:12s} {'/'.join(sorted(paths)):>9s} {statistics.median(runs):8.3f} "
                  f"{1000 * statistics.median(probes):9.3f} {statistics.median(shares):6.2f}%")
        print(f"RESULT probe_share={statistics.median(shares_all):.2f}%")
    finally:
        problem.Task.probe = original
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
