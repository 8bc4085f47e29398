"""Trackers (``--track NAME``, ``[track.NAME]``, ``evolve(track=...)``): a third party's tracker, the
echo distribution's ``jsonl``, installed with pip and found through its entry point."""

from __future__ import annotations

import json

import pytest

import gaframe

FAST = ("--env", "echo", "--evaluator", "serial", "--population", "20", "--quiet")


def lines(path):
    return [json.loads(line) for line in path.read_text().splitlines()]


def test_a_tracked_run_logs_each_generation_and_gets_the_kept_files(echo_plugin, gaframe, tmp_path):
    out = tmp_path / "run"
    assert gaframe("run", *FAST, "--seed", "3", "--generations", "4", "--track", "jsonl", "--out", out).code == 0
    logged = lines(out / "track.jsonl")
    assert logged[0] == {"start": 0, "resumed": False, "env": "echo"}
    rows = logged[1:-1]
    history = (out / "history.csv").read_text().splitlines()[1:]
    assert [r["generation"] for r in rows] == [1, 2, 3, 4] and len(history) == 4
    assert [f"{r['best']:.6f}" for r in rows] == [f"{float(h.split(',')[1]):.6f}" for h in history]
    assert all(r["median"] <= r["best"] for r in rows)
    files = logged[-1]["files"]
    assert {"elitist.json", "result.json", "history.csv", "config.toml"} <= set(files)
    assert not {"checkpoint.npz", "tracking.json", ".lock"} & set(files)
    assert json.loads((out / "tracking.json").read_text()) == {"jsonl": {"path": str(out / "track.jsonl")}}


def test_an_installed_tracker_logs_only_when_asked(echo_plugin, gaframe, tmp_path):
    assert gaframe("run", *FAST, "--seed", "3", "--generations", "2", "--out", tmp_path / "r").code == 0
    assert not (tmp_path / "r" / "track.jsonl").exists() and not (tmp_path / "r" / "tracking.json").exists()


def test_the_same_run_tracked_or_not_plays_the_same(echo_plugin, gaframe, tmp_path):
    args = (*FAST, "--seed", "8", "--generations", "5")
    assert gaframe("run", *args, "--out", tmp_path / "plain").code == 0
    assert gaframe("run", *args, "--track", "jsonl", "--out", tmp_path / "tracked").code == 0
    cols = lambda d: [line.split(",")[:5] for line in (d / "history.csv").read_text().splitlines()]
    assert cols(tmp_path / "plain") == cols(tmp_path / "tracked")
    assert (tmp_path / "plain" / "elitist.json").read_bytes() == (tmp_path / "tracked" / "elitist.json").read_bytes()


def test_resume_hands_the_tracker_its_state_back_and_it_goes_on(echo_plugin, gaframe, tmp_path):
    out = tmp_path / "run"
    assert gaframe("run", *FAST, "--seed", "5", "--generations", "2", "--track", "jsonl", "--out", out).code == 0
    assert gaframe("resume", out, "--generations", "4", "--quiet").code == 0  # config.toml keeps [track.jsonl]
    logged = lines(out / "track.jsonl")
    assert logged[0]["resumed"] is False and logged[4] == {"start": 2, "resumed": True, "env": "echo"}
    assert [r["generation"] for r in logged if "generation" in r] == [1, 2, 3, 4]


def test_the_config_file_and_the_python_api_turn_tracking_on(echo_plugin, gaframe, tmp_path):
    config = tmp_path / "run.toml"
    config.write_text(f'env = "echo"\npopulation = 20\ngenerations = 2\n\n'
                      f'[track.jsonl]\npath = "{tmp_path / "from-toml.jsonl"}"\n')
    assert gaframe("run", "--config", config, "--quiet", "--out", tmp_path / "a").code == 0
    assert len(lines(tmp_path / "from-toml.jsonl")) == 4
    gaframe_result = gaframe_evolve(tmp_path)
    assert gaframe_result.generations == 2 and len(lines(tmp_path / "b" / "track.jsonl")) == 4


def gaframe_evolve(tmp_path):
    return gaframe.evolve("echo", seed=2, population=20, generations=2, out=tmp_path / "b", track="jsonl")


@pytest.mark.parametrize("args, message", [
    (("--track", "nope"), "unknown tracker 'nope'. Available: jsonl, mlflow"),
    (("--track", "jsonl", "--set", "track.jsonl.colour=red"), "colour"),
    (("--set", "track.jsonl=1"), "track.NAME.KEY"),
])
def test_a_tracking_mistake_is_one_line_before_anything_is_written(echo_plugin, gaframe, tmp_path, args, message):
    res = gaframe("run", *FAST, "--generations", "2", *args, "--out", tmp_path / "r")
    assert res.code == 2 and len(res.err.strip().splitlines()) == 1 and message in res.err, res.err
    assert not (tmp_path / "r").exists()


def test_a_tracker_that_fails_is_named_and_the_run_stops(echo_plugin, gaframe, tmp_path):
    (tmp_path / "dir.jsonl").mkdir()  # open(..., "a") on a directory fails in the tracker's start
    res = gaframe("run", *FAST, "--generations", "2", "--track", "jsonl",
                  "--set", f"track.jsonl.path={tmp_path / 'dir.jsonl'}", "--out", tmp_path / "r")
    assert res.code != 0 and len(res.err.strip().splitlines()) == 1
    assert "tracker 'jsonl' (gaframe-echo 0.4.0)" in res.err and "in start()" in res.err, res.err
    assert not (tmp_path / "r").exists()  # nothing was played: no run directory is left


def test_a_sweep_tracks_every_run(echo_plugin, gaframe, tmp_path):
    res = gaframe("sweep", "--env", "echo", "--seeds", "1-2", "--vary", "length=8|16", "--population", "20",
                  "--generations", "2", "--track", "jsonl", "--out", tmp_path / "s")
    assert res.code == 0, res.err
    tracked = sorted(tmp_path.glob("s/**/track.jsonl"))
    assert len(tracked) == 4 and all(len(lines(p)) == 4 for p in tracked)


def test_resume_where_a_tracker_is_not_installed_says_how_to_go_on_without_it(echo_plugin, gaframe, tmp_path):
    out = tmp_path / "run"
    assert gaframe("run", *FAST, "--seed", "5", "--generations", "2", "--track", "jsonl", "--out", out).code == 0
    config = out / "config.toml"
    config.write_text(config.read_text().replace("[track.jsonl]", "[track.aim]"))  # made where Aim's plugin was
    res = gaframe("resume", out, "--generations", "3", "--quiet")
    assert res.code == 2 and len(res.err.strip().splitlines()) == 1
    assert "unknown tracker 'aim'" in res.err and f"remove [track.aim] from {config}" in res.err, res.err
    config.write_text(config.read_text().replace("[track.aim]\n", ""))
    assert gaframe("resume", out, "--generations", "3", "--quiet").code == 0  # the run itself never needed it


def test_a_tracked_sweep_resumes_with_or_without_track(echo_plugin, gaframe, tmp_path):
    args = ("sweep", "--env", "echo", "--seeds", "1-2", "--population", "20", "--generations", "2",
            "--out", tmp_path / "s")
    assert gaframe(*args, "--track", "jsonl").code == 0
    res = gaframe(*args, "--resume")  # tracking plays nothing: not a setting the resume must match
    assert res.code == 0, res.err
    assert len(sorted(tmp_path.glob("s/**/track.jsonl"))) == 2
