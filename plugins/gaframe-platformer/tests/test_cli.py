"""`gaframe run --env platformer` as a user runs it."""

import json

import pytest

PAPER = ("--population", "100", "--crossover-rate", "0.9", "--mutation-rate", "0.05", "--generations", "100")


def test_the_paper_parameters_reach_the_flag_on_the_default_level(gaframe, tmp_path):
    out = tmp_path / "run"
    code, printed, err = gaframe("run", "--env", "platformer", *PAPER, "--seed", "0", "--evaluator", "serial",
                                 "--out", out)
    assert code == 0, err
    assert json.loads((out / "result.json").read_text())["solved"]
    elitist = json.loads((out / "elitist.json").read_text())
    assert elitist["layout"] == {"n": 12, "k": 2, "m": 1} and 0 < elitist["used_entries"] < 4096
    assert elitist["table_slimmed"] and len(elitist["table"]) == elitist["used_entries"]
    assert len(elitist["bits"]) == 4096 * 2
    assert any(r.startswith("enemy/hole ") and " wall " in r for r in elitist["rules"])
    assert (out / "trajectory.png").read_bytes()[:4] == b"\x89PNG"


def png_size(path) -> tuple[int, int]:
    """Width and height from a PNG's IHDR chunk."""
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    return int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")


def test_train_on_two_levels_and_eval_on_a_generated_one(gaframe, tmp_path):
    out = tmp_path / "run"
    assert gaframe("run", "--env", "platformer", "--set", "level=default,gaps", "--seed", "1",
                   "--generations", "5", "--evaluator", "serial", "--out", out, "--quiet").code == 0
    assert len(json.loads((out / "result.json").read_text())["scenario_fitness"]) == 2
    code, printed, err = gaframe("eval", out, "--set", "level=generated", "--set", "difficulty=2",
                                 "--set", "level_seed=7", "--png", tmp_path / "generated.png")
    assert code == 0, err
    assert printed.startswith("level generated-d2-s7: fitness ")  # the game labels a generated level with its parameters
    code, printed, err = gaframe("eval", out)
    assert code == 0, err
    assert [line.split(":")[0] for line in printed.strip().splitlines()[:2]] == ["level default", "level gaps"]
    # the run's picture has a panel per level, one under the other: twice as high as the one-level picture
    (width, height), (one_width, one_height) = png_size(out / "trajectory.png"), png_size(tmp_path / "generated.png")
    assert width == one_width and height == 2 * one_height


def test_aggregate_min_is_the_least_level_fitness(gaframe, tmp_path):
    out = tmp_path / "run"
    code, _, err = gaframe("run", "--env", "platformer", "--seed", "0", "--generations", "1", "--population", "20",
                           "--set", "level=default,gauntlet", "--set", "aggregate=min", "--evaluator", "serial",
                           "--out", out, "--quiet")
    assert code == 0, err
    result = json.loads((out / "result.json").read_text())
    fitness = result["scenario_fitness"]
    assert len(fitness) == 2 and min(fitness) < max(fitness)  # so the min is not the mean
    assert result["best_fitness"] == pytest.approx(min(fitness))


def test_aggregate_max_is_refused_in_one_line(gaframe, tmp_path):
    code, _, err = gaframe("run", "--env", "platformer", "--set", "level=default,gaps", "--set", "aggregate=max",
                           "--out", tmp_path / "never")
    assert code == 2 and err.startswith("error: ") and "aggregate must be 'mean' or 'min', got 'max'" in err
    assert len(err.strip().splitlines()) == 1 and not (tmp_path / "never").exists()


def test_a_bad_level_file_is_a_one_line_error(gaframe, tmp_path):
    path = tmp_path / "bad.level"
    path.write_text("....\n.S.F\n##\n")
    code, _, err = gaframe("run", "--env", "platformer", "--set", f"level={path}", "--out", tmp_path / "never")
    assert code == 2 and f"{path}:3: row is 2 tiles wide" in err and len(err.strip().splitlines()) == 1


def test_a_difficulty_out_of_range_is_a_one_line_error(gaframe, tmp_path):
    code, _, err = gaframe("run", "--env", "platformer", "--set", "level=generated", "--set", "difficulty=9",
                           "--out", tmp_path / "never")
    assert code == 2 and "difficulty must be in [1, 5]" in err
