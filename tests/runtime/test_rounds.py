"""Iterated learning: `gaframe run --rounds N --stagnation G`, recorded, resumed exactly, old runs still read.

Played on the real maze with the paper's fitness (`collected`) and m = 3, which no table
solves on the default map: every round runs to its end, so the rounds are all there to see.
"""

import json
import signal
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import pytest

from gaframe.runtime.directory import RunDirectory

MAZE = ("--env", "maze", "-m", "3", "--fitness", "collected", "--evaluator", "serial", "--quiet")
GAFRAME = Path(sys.executable).with_name("gaframe")


def history(path: Path) -> list[list[str]]:
    return [line.split(",") for line in (path / "history.csv").read_text().splitlines()]


def result(path: Path) -> dict:
    return json.loads((path / "result.json").read_text())


def test_one_round_is_the_run_of_before_and_the_first_of_several(gaframe, tmp_path):
    assert gaframe("run", *MAZE, "--seed", "3", "--generations", "15", "--out", tmp_path / "plain").code == 0
    assert gaframe("run", *MAZE, "--seed", "3", "--generations", "15", "--rounds", "1",
                   "--out", tmp_path / "one").code == 0
    assert gaframe("run", *MAZE, "--seed", "3", "--generations", "15", "--rounds", "3",
                   "--out", tmp_path / "three").code == 0
    plain, three = history(tmp_path / "plain"), history(tmp_path / "three")
    assert plain[0] == ["generation", "best", "mean", "std", "evaluations", "round", "seconds"]
    cut = lambda rows: [r[:6] for r in rows]  # noqa: E731  (seconds differ)
    assert cut(history(tmp_path / "one")) == cut(plain)
    assert cut(three[:16]) == cut(plain)  # round 1 of three is the one-round run
    assert [r[5] for r in three[1:]] == ["1"] * 15 + ["2"] * 15 + ["3"] * 15
    assert [int(r[0]) for r in three[1:]] == list(range(1, 46))  # generations go on counting
    done = result(tmp_path / "three")
    assert (done["generations"], done["round"], done["round_starts"], done["solved"]) == (45, 3, [0, 15, 30], False)
    assert result(tmp_path / "plain")["round"] == 1 and result(tmp_path / "plain")["round_starts"] == [0]


def test_a_round_starts_from_the_elitist(gaframe, tmp_path):
    out = tmp_path / "run"
    assert gaframe("run", *MAZE, "--seed", "1", "--generations", "10", "--rounds", "2", "--out", out).code == 0
    rows = history(out)[1:]
    best_of_round_1 = max(float(r[1]) for r in rows[:10])
    assert float(rows[10][1]) == best_of_round_1  # the elitist is in round 2's first population
    # half the population is the elitist's mutants: round 2 starts far above a random population
    first_mean = float(rows[0][2])
    assert float(rows[10][2]) > first_mean + 0.2 * best_of_round_1, (rows[0], rows[10])


def test_stagnation_ends_a_round_when_the_best_has_not_improved(gaframe, tmp_path):
    out = tmp_path / "run"
    assert gaframe("run", *MAZE, "--seed", "2", "--generations", "100", "--rounds", "3", "--stagnation", "6",
                   "--out", out).code == 0
    rows = [(int(r[0]), float(r[1]), int(r[5])) for r in history(out)[1:]]
    done = result(out)
    starts = done["round_starts"]
    assert done["round"] == 3 and len(starts) == 3 and done["generations"] == rows[-1][0] < 300
    ends = [*starts[1:], done["generations"]]
    so_far = -1.0
    for start, end in zip(starts, ends):
        mine = [r for r in rows if start < r[0] <= end]
        assert {r[2] for r in mine} == {starts.index(start) + 1}
        improved = start  # the generation of the round's last improvement of the run's best
        for generation, best, _ in mine:
            if best > so_far:
                so_far, improved = best, generation
        assert end - improved == 6, (start, end, improved)  # ended exactly when 6 passed without one


def test_resume_after_a_kill_mid_round_gives_the_uncut_run(tmp_path):
    args = [*MAZE, "--seed", "4", "--generations", "60", "--rounds", "3"]
    out = tmp_path / "cut"
    proc = subprocess.Popen([str(GAFRAME), "run", *args, "--out", str(out)], stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    seen = 0
    while time.time() < deadline and proc.poll() is None:
        try:
            with warnings.catch_warnings():  # caught between the two renames: the one before it is read
                warnings.simplefilter("ignore")
                seen = RunDirectory.open(out).read_checkpoint()[1]["rounds"]["round"]
        except Exception:  # noqa: BLE001  (not written yet)
            seen = 0
        if seen >= 2:
            break
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)  # no handler runs: whatever the last checkpoint holds
    proc.communicate(timeout=30)
    assert seen >= 2, "the run did not reach round 2 in time"
    meta = RunDirectory.open(out).read_checkpoint()[1]
    assert meta["rounds"]["round"] >= 2 and not (out / "result.json").exists()
    resumed = subprocess.run([str(GAFRAME), "resume", str(out), "--quiet"], capture_output=True, text=True)
    assert resumed.returncode == 0, resumed.stderr
    whole = tmp_path / "whole"
    assert subprocess.run([str(GAFRAME), "run", *args, "--out", str(whole)]).returncode == 0
    cut = lambda rows: [r[:6] for r in rows]  # noqa: E731
    assert cut(history(out)) == cut(history(whole))
    assert (out / "elitist.json").read_text() == (whole / "elitist.json").read_text()
    a, b = result(out), result(whole)
    for key in ("best_fitness", "generations", "evaluations", "round", "round_starts", "elitist_seed"):
        assert a[key] == b[key], key


def test_an_observer_stop_mid_round_then_resume_is_the_uncut_run(tmp_path):
    from gaframe.runtime.config import RunConfig
    from gaframe.runtime.run import Run

    config = RunConfig(env="maze", series_length=3, fitness="collected", evaluator="serial", generations=8,
                       rounds=3, stagnation=5, seed=9)
    cut = Run(config, tmp_path / "cut", on_generation=lambda stats: stats.generation == 11)
    cut.execute()
    assert cut.round == 2 and cut.generation == 11
    resumed = Run.resume(tmp_path / "cut")
    resumed.execute()
    whole = Run(config, tmp_path / "whole")
    whole.execute()
    assert resumed.history[-1]["generation"] == whole.history[-1]["generation"] > 11
    assert [dict(r, seconds=0) for r in resumed.history] == [dict(r, seconds=0) for r in whole.history]
    assert np.array_equal(resumed.best_genome, whole.best_genome)
    assert resumed.round_starts == whole.round_starts


def test_a_run_directory_from_before_rounds_still_shows_and_resumes(gaframe, tmp_path):
    args = (*MAZE, "--seed", "6")
    old = tmp_path / "old"
    assert gaframe("run", *args, "--generations", "5", "--out", old).code == 0
    # as gaframe 0.2 wrote it: no round column, no rounds in the checkpoint, result.json or config.toml
    directory = RunDirectory.open(old)
    arrays, meta = directory.read_checkpoint()
    del meta["rounds"]
    meta["history"] = [{k: v for k, v in row.items() if k != "round"} for row in meta["history"]]
    meta["config"] = {k: v for k, v in meta["config"].items() if k not in ("rounds", "stagnation")}
    directory.write_checkpoint(arrays, meta)
    (old / "checkpoint.prev.npz").unlink()
    lines = (old / "history.csv").read_text().splitlines()
    (old / "history.csv").write_text("\n".join(",".join(line.split(",")[:5] + line.split(",")[6:]) for line in lines)
                                     + "\n")
    data = result(old)
    del data["round"], data["round_starts"]
    (old / "result.json").write_text(json.dumps(data))
    toml = (old / "config.toml").read_text()
    (old / "config.toml").write_text("".join(line for line in toml.splitlines(True) if not line.startswith("rounds")))
    assert "rounds" not in (old / "config.toml").read_text()
    shown = gaframe("show", old)
    assert shown.code == 0 and "not solved in 5 generations" in shown.out and "round" not in shown.out
    assert RunDirectory.open(old).read_history()[-1]["round"] == 1
    assert gaframe("resume", old, "--generations", "9", "--quiet").code == 0
    assert gaframe("run", *args, "--generations", "9", "--out", tmp_path / "new").code == 0
    cut = lambda rows: [r[:6] for r in rows]  # noqa: E731
    assert cut(history(old)) == cut(history(tmp_path / "new"))
    assert result(old)["round"] == 1


def test_resume_of_a_finished_run_of_rounds_says_what_would_go_on(gaframe, tmp_path):
    out = tmp_path / "run"
    assert gaframe("run", *MAZE, "--seed", "1", "--generations", "4", "--rounds", "2", "--out", out).code == 0
    refused = gaframe("resume", out)
    assert refused.code == 2 and "already played its 2 round(s), 8 generations" in refused.err
    assert "--generations N with N > 4" in refused.err
    assert gaframe("resume", out, "--generations", "6", "--quiet").code == 0  # lengthens the last round
    assert result(out)["generations"] == 10 and result(out)["round_starts"] == [0, 4]
    assert gaframe("run", *MAZE, "--seed", "1", "--generations", "50", "--rounds", "1", "--stagnation", "3",
                   "--out", tmp_path / "s").code == 0
    refused = gaframe("resume", tmp_path / "s", "--generations", "80")
    assert refused.code == 2 and "without improvement (stagnation 3)" in refused.err


@pytest.mark.parametrize("args, message", [
    (("--rounds", "0"), "rounds must be an integer >= 1, got 0"),
    (("--stagnation", "0"), "stagnation must be an integer >= 1, got 0"),
])
def test_bad_rounds_are_one_line_and_write_nothing(gaframe, tmp_path, args, message):
    done = gaframe("run", *MAZE, *args, "--out", tmp_path / "x")
    assert done.code == 2 and done.err.strip() == f"error: {message}"
    assert not (tmp_path / "x").exists()
