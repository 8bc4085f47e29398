"""``--track tensorboard``: real runs' event files, read back with TensorBoard's own EventAccumulator."""

from __future__ import annotations

import json

import numpy as np
import pytest
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

import gaframe
from gaframe.testing import invoke

MAZE = ("--env", "maze", "--evaluator", "serial", "--quiet")


def events(logdir):
    accumulator = EventAccumulator(str(logdir), size_guidance={"scalars": 0, "histograms": 0})
    accumulator.Reload()
    return accumulator


def history(run_dir, column):
    lines = (run_dir / "history.csv").read_text().splitlines()
    at = lines[0].split(",").index(column)
    return [(int(line.split(",")[0]), float(line.split(",")[at])) for line in lines[1:]]


def test_a_run_writes_its_scalars_and_a_fitness_histogram_a_generation(tmp_path):
    out = tmp_path / "run"
    assert invoke("run", *MAZE, "--seed", "1", "--track", "tensorboard", "--out", out).code == 0
    read = events(out / "tensorboard")
    assert {"best", "mean", "std", "evaluations", "seconds", "round", "best_fitness", "solved"} <= \
        set(read.Tags()["scalars"])
    for key in ("best", "mean", "std", "evaluations"):
        logged = [(e.step, e.value) for e in read.Scalars(key)]
        assert [s for s, _ in logged] == [s for s, _ in history(out, key)]
        # TensorBoard keeps float32; history.csv 6 decimals
        assert [v for _, v in logged] == pytest.approx([v for _, v in history(out, key)], rel=1e-6, abs=1e-6)
    histograms = read.Histograms("fitness")
    assert [h.step for h in histograms] == [s for s, _ in history(out, "best")]
    last = histograms[-1].histogram_value
    assert last.num == 100 and last.max == pytest.approx(history(out, "best")[-1][1], abs=1e-6)
    assert sum(last.bucket) == 100
    result = json.loads((out / "result.json").read_text())
    assert read.Scalars("solved")[-1].value == float(result["solved"])


def test_resume_appends_and_tensorboard_shows_each_generation_once(tmp_path):
    out = tmp_path / "run"
    assert invoke("run", *MAZE, "--seed", "6", "--generations", "3", "--track", "tensorboard", "--out", out).code == 0
    assert invoke("resume", out, "--generations", "7", "--quiet").code == 0
    read = events(out / "tensorboard")
    assert [e.step for e in read.Scalars("best")] == list(range(1, 8))
    assert [e.value for e in read.Scalars("best")] == pytest.approx([v for _, v in history(out, "best")], abs=1e-6)


def test_the_python_api_takes_a_logdir_for_a_run_kept_in_memory(tmp_path):
    result = gaframe.evolve("maze", seed=2, generations=3, track={"tensorboard": {"logdir": str(tmp_path / "tb"),
                                                                                   "bins": 5}})
    read = events(tmp_path / "tb")
    assert [e.step for e in read.Scalars("best")] == [1, 2, 3]
    assert all(len(h.histogram_value.bucket) <= 5 for h in read.Histograms("fitness"))
    assert np.isclose(read.Scalars("best")[-1].value, result.best_fitness)


def test_a_run_kept_in_memory_without_a_logdir_is_told_to_give_one():
    with pytest.raises(gaframe.GaframeError, match="pass logdir="):
        gaframe.evolve("maze", seed=2, generations=2, track="tensorboard")


@pytest.mark.parametrize("value, message", [("0", "bins must be a whole number >= 1, not 0"),
                                            ("2.5", "option 'bins' must be an integer, got 2.5"),
                                            ("many", "option 'bins' must be an integer, got 'many'")])
def test_a_bad_bins_option_is_one_line(tmp_path, value, message):
    res = invoke("run", *MAZE, "--generations", "2", "--track", "tensorboard", "--set", f"track.tensorboard.bins={value}",
                 "--out", tmp_path / "r")
    assert res.code == 2 and len(res.err.strip().splitlines()) == 1 and message in res.err, res.err
    assert not (tmp_path / "r").exists()
