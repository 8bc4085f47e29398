"""`gaframe explain`, `gaframe slim` and `gaframe eval --controller`, on real runs of the built-in games."""

import csv
import io
import json
import warnings
from pathlib import Path

import numpy as np
import pytest

from gaframe.runtime.problem import Problem
from gaframe.tools.explain import (canonical_codes, describers, explain, open_elitist, played, series_alternatives,
                             variant_genomes)
from gaframe.contract.table import TableLayout

RUNS = {  # small real runs: each solves in a few generations
    "platformer": ("--env", "platformer", "--set", "level=walls", "--seed", "1"),
    "vehicle": ("--env", "vehicle", "--set", "course=pillars", "--seed", "1"),
    "maze": ("--env", "maze", "--set", "map=default", "-m", "4", "--seed", "1"),
    "two courses": ("--env", "vehicle", "--set", "course=oval,chicane", "--set", "aggregate=min", "--seed", "4"),
}


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    from gaframe.testing import invoke

    root = tmp_path_factory.mktemp("runs")
    out = {}
    for name, args in RUNS.items():
        result = invoke("run", *args, "--quiet", "--out", root / name.replace(" ", "-"))
        assert result.code == 0, result.err
        out[name] = root / name.replace(" ", "-")
    return out


def reference_fitness(elitist, genome):
    """A variant table's fitness as `gaframe eval` would give it: one episode at a time, the plain game."""
    with warnings.catch_warnings():  # "playing one episode at a time": that is the point here
        warnings.simplefilter("ignore")
        task = Problem.of(elitist.config.replace(rollout="reference")).build()
    return task.fitness_of(task.play(genome, elitist.seed))


@pytest.mark.parametrize("game", ["platformer", "vehicle"])
def test_the_ablation_gives_each_variant_the_fitness_a_normal_evaluation_gives(runs, game):
    report = explain(runs[game])
    elitist = open_elitist(runs[game])
    recorded = json.loads((runs[game] / "result.json").read_text())
    assert report.fitness == recorded["best_fitness"] == report.recorded_fitness
    assert report.evaluation_path == "batch" and report.variants > 0
    checked = 0
    for entry in report.entries:
        for alt in entry.alternatives:
            genome = variant_genomes(elitist.task.layout, elitist.genome, [(entry.code, tuple(alt.codes))])[0]
            table = elitist.task.layout.decode(genome)
            assert list(table[entry.code]) == alt.codes  # the variant changes that entry, nothing else
            assert (np.delete(table, entry.code, axis=0) == np.delete(elitist.task.layout.decode(elitist.genome),
                                                                      entry.code, axis=0)).all()
            alone = float(elitist.task.evaluate(genome[None, :], elitist.seed)[0])
            assert alt.fitness == alone == reference_fitness(elitist, genome), (entry.key, alt.codes)
            checked += 1
        assert entry.essential == all(a.fitness < report.fitness for a in entry.alternatives)
    assert checked == report.variants


def test_the_maze_ablation_of_whole_series_matches_a_sample_of_normal_evaluations(runs):
    report = explain(runs["maze"])
    elitist = open_elitist(runs["maze"])
    layout = elitist.task.layout
    assert report.mode == "all" and layout.m == 4
    assert all(len(e.alternatives) == 4**4 - 1 for e in report.entries)  # every other series of 4 moves
    rng = np.random.default_rng(0)
    pairs = [(e, a) for e in report.entries for a in e.alternatives]
    for i in rng.choice(len(pairs), 25, replace=False):
        entry, alt = pairs[i]
        genome = variant_genomes(layout, elitist.genome, [(entry.code, tuple(alt.codes))])[0]
        assert alt.fitness == reference_fitness(elitist, genome)


def test_positions_ablates_each_action_of_the_series_over_the_other_actions(runs):
    report = explain(runs["maze"], alternatives="positions")
    assert report.mode == "positions"
    for entry in report.entries:
        assert len(entry.alternatives) == 4 * 3
        for alt in entry.alternatives:
            assert sum(a != b for a, b in zip(alt.codes, entry.codes)) == 1


def test_series_alternatives_count_codes_that_play_one_action_once(runs):
    layout = TableLayout(5, 2, 1)
    task = open_elitist(runs["vehicle"]).task
    canon = canonical_codes(task)
    assert canon == [0, 1, 2, 0]  # the vehicle's code 3 is straight, as code 0 is
    assert series_alternatives(layout, [0], "all", canon) == [(1,), (2,)]
    assert series_alternatives(layout, [3], "all", canon) == [(1,), (2,)]
    assert series_alternatives(layout, [1], "all", canon) == [(0,), (2,)]
    big = TableLayout(4, 2, 5)
    assert len(series_alternatives(big, [0] * 5, "auto")) == 5 * 3  # 4^5 series: per position
    assert len(series_alternatives(big, [0] * 5, "all")) == 4**5 - 1


def test_decisions_are_counted_per_entry_and_the_used_entries_are_the_run_s(runs):
    for game, path in runs.items():
        elitist = open_elitist(path)
        episodes, counts = played(elitist.task, elitist.genome, elitist.seed)
        assert counts.sum() == sum(e.decisions for e in episodes)
        used = np.zeros(elitist.task.layout.entries, dtype=bool)
        for e in episodes:
            used |= e.visited
        assert ((counts > 0) == used).all()
        recorded = json.loads((path / "elitist.json").read_text())
        assert recorded["used_entries"] == int(used.sum()), game


def test_the_processes_evaluator_gives_the_serial_ablation(runs):
    assert (explain(runs["vehicle"], evaluator="processes").to_dict()["entries"]
            == explain(runs["vehicle"], evaluator="serial").to_dict()["entries"])


def test_explain_names_the_scenarios_and_how_they_combine(runs):
    report = explain(runs["two courses"])
    assert report.scenarios == ["course oval", "course chicane"] and report.aggregate == "min"
    assert "(course oval, course chicane, min over them)" in report.header()


def test_explain_prints_text_json_csv_and_markdown(runs, gaframe):
    path = runs["platformer"]
    text = gaframe("explain", path)
    assert text.code == 0, text.err
    assert "entries used" in text.out and "enemy/hole" in text.out
    data = json.loads(gaframe("explain", path, "--format", "json").out)
    assert data["entries_total"] == 4096 and data["entries_used"] == len(data["entries"])
    assert data["entries_essential"] == sum(e["essential"] for e in data["entries"])
    assert all(e["decisions"] > 0 and e["perception"].startswith("enemy/hole") for e in data["entries"])
    rows = list(csv.DictReader(io.StringIO(gaframe("explain", path, "--format", "csv").out)))
    assert [int(r["code"]) for r in rows] == [e["code"] for e in data["entries"]]
    md = gaframe("explain", path, "--format", "markdown").out
    assert md.count("\n| `") == data["entries_used"]


def test_a_perception_without_describe_is_named_by_its_bits(runs):
    class Plain:  # a third party's perception with no describe method
        n = 5

        def __call__(self, observation):
            return 0

    task = open_elitist(runs["vehicle"]).task
    task.perception = Plain()
    describe, describe_series = describers(task)
    assert describe(0b10100) == "code 10100"
    assert describe_series([1, 2]) == "turn left, turn right"


def play_all(task, genome, seed):
    return [(e.steps, e.reward, e.terminated, e.truncated, e.visited.tolist(), json.dumps(e.trace, default=str))
            for e in task.play(genome, seed)]


@pytest.mark.parametrize("game", list(RUNS))
def test_a_slimmed_controller_plays_exactly_the_run_s_episodes(runs, gaframe, tmp_path, game):
    path = runs[game]
    out = tmp_path / "c.json"
    done = gaframe("slim", path, "--out", out)
    assert done.code == 0, done.err
    data = json.loads(out.read_text())
    recorded = json.loads((path / "elitist.json").read_text())
    assert len(data["entries"]) == data["entries_used"] == recorded["used_entries"]
    assert gaframe("eval", "--controller", out).out == gaframe("eval", path).out
    result = json.loads((path / "result.json").read_text())
    lines = gaframe("eval", "--controller", out).out.splitlines()
    assert float(lines[-1].split()[-1]) == round(result["best_fitness"], 4)

    from gaframe.tools.slim import load

    elitist = open_elitist(path)
    controller = load(out)
    same = play_all(elitist.task, elitist.genome, elitist.seed)
    assert play_all(elitist.task, controller.genome(), controller.seed) == same  # every step's info
    assert elitist.task.scenario_fitness(elitist.task.play(controller.genome(), controller.seed)) == \
        result["scenario_fitness"]
    other = tmp_path / "other.json"  # whatever the default, codes never seen are never played
    assert gaframe("slim", path, "--out", other, "--default", "0").code == 0
    assert json.loads(other.read_text())["default"]["codes"] == [0] * elitist.task.layout.m
    assert play_all(elitist.task, load(other).genome(), controller.seed) == same


def test_the_most_frequent_default_is_the_busiest_entry_s_series(runs, tmp_path):
    from gaframe.tools.slim import slim

    data = slim(runs["platformer"], tmp_path / "c.json")
    busiest = max(data["entries"].values(), key=lambda e: e["decisions"])
    assert data["default"] == {"rule": "most-frequent", "codes": busiest["codes"], "actions": busiest["actions"]}


def test_a_controller_plays_in_another_setting_and_in_the_same_game_named_with_env(runs, gaframe, tmp_path):
    out = tmp_path / "c.json"
    assert gaframe("slim", runs["vehicle"], "--out", out).code == 0
    named = gaframe("eval", "--controller", out, "--env", "vehicle")
    assert named.code == 0 and named.out == gaframe("eval", runs["vehicle"]).out
    moved = gaframe("eval", "--controller", out, "--set", "course=oval")
    assert moved.code == 0 and moved.out.startswith("course oval: fitness")
    wrong = gaframe("eval", "--controller", out, "--env", "maze")
    # the maze, at the controller's m
    assert wrong.code == 2 and "n=5, k=2, m=1" in wrong.err and "needs n=4, k=2, m=1" in wrong.err


def test_slim_never_overwrites_a_file(runs, gaframe, tmp_path):
    out = tmp_path / "mine.json"
    out.write_text("keep me")
    done = gaframe("slim", runs["vehicle"], "--out", out)
    assert done.code == 2 and done.err.count("\n") == 1 and "already exists" in done.err
    assert out.read_text() == "keep me"


@pytest.mark.parametrize("change, says", [
    (lambda d: "{ not json", "not valid JSON"),
    (lambda d: json.dumps({**d, "format": "something"}), "format"),
    (lambda d: json.dumps({**d, "version": 9}), "version 9"),
    (lambda d: json.dumps({**d, "layout": {"n": 5, "k": "2", "m": 1}}), "layout"),
    (lambda d: json.dumps({**d, "default": {"codes": [7]}}), "\"default\""),
    (lambda d: json.dumps({**d, "entries": {"101": {"codes": [1]}}}), "entry key '101'"),
    (lambda d: json.dumps({**d, "entries": {"00000": {"codes": [1, 2]}}}), "entry '00000'"),
    (lambda d: json.dumps({**d, "entries": []}), "\"entries\""),
    (lambda d: json.dumps({**d, "seed": -1}), "seed"),
    (lambda d: json.dumps({k: v for k, v in d.items() if k != "setting"}), "setting"),
    (lambda d: "[1, 2]", "format"),
])
def test_a_bad_controller_file_is_one_line_naming_it(runs, gaframe, tmp_path, change, says):
    good = tmp_path / "good.json"
    assert gaframe("slim", runs["vehicle"], "--out", good).code == 0
    bad = tmp_path / "bad.json"
    bad.write_text(change(json.loads(good.read_text())))
    done = gaframe("eval", "--controller", bad)
    assert done.code == 2 and done.out == ""
    assert done.err.startswith("error: ") and done.err.count("\n") == 1, done.err
    assert str(bad) in done.err and says in done.err, done.err


def test_eval_and_slim_mistakes_are_one_line(runs, gaframe, tmp_path):
    for args, says in [
        (("eval",), "one of the two"),
        (("eval", runs["vehicle"], "--controller", tmp_path / "x.json"), "one of the two"),
        (("eval", runs["vehicle"], "--env", "vehicle"), "--env goes with --controller"),
        (("eval", "--controller", tmp_path / "missing.json"), "does not exist"),
        (("slim", runs["vehicle"], "--out", tmp_path / "a.json", "--default", "fly"), "'fly' is no action"),
        (("slim", runs["maze"], "--out", tmp_path / "b.json", "--default", "up,down"), "m = 4"),
        (("slim", tmp_path, "--out", tmp_path / "c.json"), "not a run directory"),
        (("slim", runs["vehicle"], "--out", tmp_path / "d.txt"), "must end in .json"),
        (("explain", tmp_path), "not a run directory"),
        (("explain", runs["vehicle"], "--format", "xml"), "xml"),
    ]:
        done = gaframe(*args)
        assert done.code == 2 and done.err.startswith("error: ") and done.err.count("\n") == 1, (args, done.err)
        assert says in done.err, (args, done.err)
    assert not any(Path(tmp_path / n).exists() for n in ("a.json", "b.json", "c.json", "d.txt"))
