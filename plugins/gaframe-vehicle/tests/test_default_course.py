"""The default course is pillars; a run made when it was the oval still evaluates and resumes on the oval."""

import csv
import json
import tomllib

import numpy as np

from gaframe.runtime.directory import RunDirectory

SMALL = ("--population", "4", "--generations", "1", "--evaluator", "serial", "--fitness", "paper")


def history(run):
    with open(run / "history.csv", newline="", encoding="utf-8") as fh:
        return [{k: v for k, v in row.items() if k != "seconds"} for row in csv.DictReader(fh)]


def test_a_new_run_records_its_default_course(gaframe, tmp_path):
    code, printed, err = gaframe("run", "--env", "vehicle", "--seed", "3", "--out", tmp_path / "run")
    assert code == 0, err
    config = tomllib.loads((tmp_path / "run" / "config.toml").read_text())
    assert config["options"]["env"]["course"] == "pillars"
    assert gaframe("eval", tmp_path / "run").out.startswith("course pillars: fitness")


def as_before_the_course_was_recorded(run):
    """What gaframe-vehicle wrote when the oval was the default: no course in config.toml, nor in the
    checkpoint's record of the configuration."""
    text = (run / "config.toml").read_text()
    assert '[options.env]\ncourse = "oval"\n' in text
    (run / "config.toml").write_text(text.replace('[options.env]\ncourse = "oval"\n', "").rstrip() + "\n")
    directory = RunDirectory.open(run)
    arrays, meta = directory.read_checkpoint()
    assert meta["config"].pop("options.env.course") == "oval"
    directory.write_checkpoint(arrays, meta)
    assert "course" not in (run / "config.toml").read_text()


def test_a_run_made_with_the_former_default_evaluates_and_resumes_on_the_oval(gaframe, tmp_path):
    # a seed whose first generation of 4 random tables does not drive the oval's laps (28% do, each)
    for seed in range(40):
        old = tmp_path / f"old-{seed}"
        assert gaframe("run", "--env", "vehicle", *SMALL, "--seed", seed, "--set", "course=oval",
                       "--out", old, "--quiet").code == 0
        if not json.loads((old / "result.json").read_text())["solved"]:
            break
    else:
        raise AssertionError("every seed solved the oval in one generation of 4")
    as_before_the_course_was_recorded(old)
    evaluated = gaframe("eval", old)
    assert evaluated.code == 0 and evaluated.out.startswith("course oval: fitness"), evaluated
    resumed = gaframe("resume", old, "--generations", "6", "--quiet")
    assert resumed.code == 0, resumed.err
    uncut = tmp_path / "uncut"
    args = [a if a != "1" else "6" for a in SMALL]
    assert gaframe("run", "--env", "vehicle", *args, "--seed", seed, "--set", "course=oval",
                   "--out", uncut, "--quiet").code == 0
    assert history(old) == history(uncut) and len(history(old)) > 1
    assert (json.loads((old / "elitist.json").read_text())["bits"] ==
            json.loads((uncut / "elitist.json").read_text())["bits"])
    assert "course" not in (old / "config.toml").read_text() or \
        tomllib.loads((old / "config.toml").read_text())["options"]["env"]["course"] == "oval"
    np.testing.assert_equal(RunDirectory.open(old).read_checkpoint()[0]["best_genome"],
                            RunDirectory.open(uncut).read_checkpoint()[0]["best_genome"])
