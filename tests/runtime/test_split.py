"""Train/test splits: --set test=... holds scenarios out of training and scores the elitist on them."""

import json

import pytest

MAZE = ("--env", "maze", "-m", "5", "--evaluator", "serial", "--quiet", "--generations", "20")


def result(path):
    return json.loads((path / "result.json").read_text())


def test_the_held_out_maps_are_scored_and_play_no_part_in_training(gaframe, tmp_path):
    assert gaframe("run", *MAZE, "--seed", "2", "--out", tmp_path / "plain").code == 0
    assert gaframe("run", *MAZE, "--seed", "2", "--set", "test=rooms,generated:3-4", "--out", tmp_path / "split").code == 0
    plain, split = result(tmp_path / "plain"), result(tmp_path / "split")
    assert plain["test_fitness"] is None and plain["test_scenarios"] == []
    cut = lambda p: [line.split(",")[:5] for line in (p / "history.csv").read_text().splitlines()]  # noqa: E731
    assert cut(tmp_path / "plain") == cut(tmp_path / "split")  # training is the same run
    assert split["test_scenarios"] == ["map rooms", "map generated-3", "map generated-4"]
    assert len(split["test_scenario_fitness"]) == 3
    assert split["test_fitness"] == pytest.approx(sum(split["test_scenario_fitness"]) / 3)
    # each held-out score is the elitist played there, as gaframe eval plays it
    shown = gaframe("eval", tmp_path / "split", "--set", "map=generated:4")
    assert f"fitness {split['test_scenario_fitness'][2]:.4f}" in shown.out.splitlines()[-1]
    # the maze does not depend on the seed: eval --seeds says so rather than play the same episodes again
    again = gaframe("eval", tmp_path / "split", "--seeds", "5")
    assert again.code == 0 and again.out.splitlines()[-1] == (
        "on 5 new seeds: the same episodes each time (maze does not depend on the seed in this setting)")


def test_train_names_the_training_scenarios_and_ranges_name_generated_seeds(gaframe, tmp_path):
    assert gaframe("run", *MAZE, "--seed", "1", "--set", "train=generated:0-2", "--set", "test=generated:10",
                   "--out", tmp_path / "a").code == 0
    assert gaframe("run", *MAZE, "--seed", "1", "--set", "map=generated:0,generated:1,generated:2",
                   "--set", "test=generated:10", "--out", tmp_path / "b").code == 0
    a, b = result(tmp_path / "a"), result(tmp_path / "b")
    assert len(a["scenario_fitness"]) == 3 and a["scenario_fitness"] == b["scenario_fitness"]
    assert a["test_fitness"] == b["test_fitness"] and a["test_scenarios"] == ["map generated-10"]


@pytest.mark.parametrize("env, train, test", [
    ("vehicle", "course=oval", "test=chicane,pillars"),
    ("platformer", "level=walls", "test=gaps,generated:1"),
])
def test_every_game_holds_out_its_own_scenarios(gaframe, tmp_path, env, train, test):
    out = tmp_path / env
    done = gaframe("run", "--env", env, "--evaluator", "serial", "--quiet", "--generations", "3",
                   "--population", "20", "--seed", "0", "--set", train, "--set", test, "--out", out)
    assert done.code == 0, done.err
    held = result(out)
    assert len(held["test_scenario_fitness"]) == 2 and 0 <= held["test_fitness"] <= 1


@pytest.mark.parametrize("args, message", [
    (("--set", "test=nowhere"), "test=: unknown map 'nowhere'"),
    (("--set", "test=generated:5-2"), "a range of seeds is generated:LOW-HIGH"),
])
def test_a_bad_split_is_one_line_and_writes_nothing(gaframe, tmp_path, args, message):
    done = gaframe("run", *MAZE, *args, "--out", tmp_path / "x")
    assert done.code == 2 and done.err.startswith("error: ") and message in done.err, done.err
    assert len(done.err.strip().splitlines()) == 1 and not (tmp_path / "x").exists()


def test_a_sweep_summary_gives_the_held_out_median_only_where_scenarios_are_held_out(gaframe, tmp_path):
    import csv
    import statistics

    base = ("sweep", "--env", "maze", "--seeds", "3", "--generations", "3", "--vary", "series_length=4")
    assert gaframe(*base, "--set", "test=rooms", "--out", tmp_path / "held").code == 0
    assert gaframe(*base, "--out", tmp_path / "plain").code == 0
    [row] = list(csv.DictReader(open(tmp_path / "held" / "summary.csv")))
    runs = [result(tmp_path / "held" / "series_length=4" / f"seed-{s}") for s in range(3)]
    assert float(row["median_test_fitness"]) == round(statistics.median(r["test_fitness"] for r in runs), 4)
    assert "median_test_fitness" not in open(tmp_path / "plain" / "summary.csv").readline()
