"""`gaframe run --env vehicle` as a user runs it."""

import json

import numpy as np
import pytest

PAPER = ("--population", "100", "--crossover-rate", "0.9", "--mutation-rate", "0.05", "--generations", "100")


def test_the_paper_parameters_solve_the_default_course(gaframe, tmp_path):
    code, out, err = gaframe("run", "--env", "vehicle", *PAPER, "--seed", "1", "--evaluator", "serial",
                             "--out", tmp_path / "run")
    assert code == 0, err
    result = json.loads((tmp_path / "run" / "result.json").read_text())
    assert result["solved"] and result["best_fitness"] == 1.0
    assert "solved" in out
    png = (tmp_path / "run" / "trajectory.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000
    elitist = json.loads((tmp_path / "run" / "elitist.json").read_text())
    assert any(rule.startswith("sensors ") and " -> turn " in rule for rule in elitist["rules"])


@pytest.mark.parametrize("course", ["hairpin", "pillars"])
def test_the_paper_fitness_solves_harder_courses(gaframe, tmp_path, course):
    code, _, err = gaframe("run", "--env", "vehicle", *PAPER, "--fitness", "paper", "--seed", "2",
                           "--set", f"course={course}", "--evaluator", "serial", "--out", tmp_path / "run")
    assert code == 0, err
    assert json.loads((tmp_path / "run" / "result.json").read_text())["solved"]


def png_size(path) -> tuple[int, int]:
    """Width and height from a PNG's IHDR chunk."""
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    return int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")


def test_train_on_two_courses_then_eval_on_an_unseen_one(gaframe, tmp_path):
    out = tmp_path / "run"
    code, _, err = gaframe("run", "--env", "vehicle", "--seed", "4", "--set", "course=oval,chicane",
                           "--evaluator", "serial", "--out", out, "--quiet")
    assert code == 0, err
    result = json.loads((out / "result.json").read_text())
    assert len(result["scenario_fitness"]) == 2
    code, printed, err = gaframe("eval", out, "--set", "course=hairpin", "--png", tmp_path / "hairpin.png")
    assert code == 0, err
    lines = printed.strip().splitlines()
    assert lines[0].startswith("course hairpin: fitness ") and lines[-1].startswith("fitness ")
    code, printed, err = gaframe("eval", out)
    assert code == 0, err
    assert [line.split(":")[0] for line in printed.strip().splitlines()[:2]] == ["course oval", "course chicane"]
    # the run's picture has a panel per course, side by side: twice as wide as the one-course picture
    (width, height), (one_width, one_height) = png_size(out / "trajectory.png"), png_size(tmp_path / "hairpin.png")
    assert height == one_height and width == 2 * one_width


def test_aggregate_min_is_the_least_course_fitness(gaframe, tmp_path):
    out = tmp_path / "run"
    code, _, err = gaframe("run", "--env", "vehicle", "--seed", "0", "--generations", "1", "--population", "20",
                           "--set", "course=oval,pillars", "--set", "aggregate=min", "--evaluator", "serial",
                           "--out", out, "--quiet")
    assert code == 0, err
    result = json.loads((out / "result.json").read_text())
    fitness = result["scenario_fitness"]
    assert len(fitness) == 2 and min(fitness) < max(fitness)  # so the min is not the mean
    assert result["best_fitness"] == pytest.approx(min(fitness))


def test_aggregate_max_is_refused_in_one_line(gaframe, tmp_path):
    code, _, err = gaframe("run", "--env", "vehicle", "--set", "course=oval,pillars", "--set", "aggregate=max",
                           "--out", tmp_path / "never")
    assert code == 2 and err.startswith("error: ") and "aggregate must be 'mean' or 'min', got 'max'" in err
    assert len(err.strip().splitlines()) == 1 and not (tmp_path / "never").exists()


def test_same_seed_same_run_with_any_number_of_workers(gaframe, tmp_path):
    # pillars: no table of seed 9 solves it in 4 generations, so all 4 are bred and compared
    args = ("run", "--env", "vehicle", "--set", "course=pillars", "--seed", "9", "--generations", "4", "--quiet")
    runs = {"serial": ("--evaluator", "serial"),
            "two": ("--evaluator", "processes", "--set", "evaluator.workers=2"),
            "three": ("--evaluator", "processes", "--set", "evaluator.workers=3")}
    for name, evaluator in runs.items():
        code, _, err = gaframe(*args, *evaluator, "--out", tmp_path / name)
        assert code == 0, err
    cols = lambda d: [r.split(",")[:5] for r in (tmp_path / d / "history.csv").read_text().splitlines()]
    assert len(cols("serial")) == 1 + 4
    elitist = lambda d: (tmp_path / d / "elitist.json").read_text()
    for name in ("two", "three"):
        assert cols(name) == cols("serial"), name
        assert elitist(name) == elitist("serial"), name


def test_jittered_starts_same_seed_same_run_with_any_number_of_workers(gaframe, tmp_path):
    """Random starts drawn from each generation's seeds: the same run serially and with 2 workers,
    and a held-out score on start seeds never trained on."""
    args = ("run", "--env", "vehicle", "--set", "course=pillars", "--set", "start_jitter=1.5", "--set",
            "heading_jitter=30", "--episodes", "3", "--validation", "4", "--set", "test=pillars", "--seed", "5",
            "--generations", "4", "--perception", "range5x2", "--quiet")
    for name, evaluator in {"serial": ("--evaluator", "serial"),
                            "two": ("--evaluator", "processes", "--set", "evaluator.workers=2")}.items():
        code, _, err = gaframe(*args, *evaluator, "--out", tmp_path / name)
        assert code == 0, err
    read = lambda d, f: (tmp_path / d / f).read_text()  # noqa: E731
    rows = lambda d: [r.split(",")[:5] for r in read(d, "history.csv").splitlines()]  # noqa: E731
    assert rows("two") == rows("serial") and read("two", "elitist.json") == read("serial", "elitist.json")
    result = json.loads(read("serial", "result.json"))
    assert result["deterministic"] is False and result["evaluation_path"] == "batch"
    assert 0 < result["test_fitness"] <= 1 and result["validation_evaluations"] == 4
    assert result["test_fitness"] == json.loads(read("two", "result.json"))["test_fitness"]
    # the held-out score, played on the batch path, is the elitist's recorded pymunk episodes' score
    from gaframe.runtime.run import Run
    from gaframe.runtime.seeds import validation_seed

    run = Run.load(tmp_path / "serial")
    test = run.test_task
    per = np.mean([test.scenario_fitness(test.play(run.best_genome, validation_seed(5, i))) for i in range(4)], axis=0)
    assert result["test_scenario_fitness"] == pytest.approx(per.tolist(), abs=1e-12)
    # gaframe eval --seeds plays the same held-out seeds
    code, out, err = gaframe("eval", tmp_path / "serial", "--seeds", "4")
    assert code == 0, err
    last = out.splitlines()[-1]
    assert last.startswith("on 4 new seeds: fitness mean ") and f"mean {result['test_fitness']:.4f}," in last, last
    solved = sum(v >= 1.0 for v in per)
    assert last.endswith(f"; {solved}/4 reach the target 1"), last


def test_a_bad_course_file_is_a_one_line_error(gaframe, tmp_path, box):
    path = box("wall 1 2 three 4")
    code, _, err = gaframe("run", "--env", "vehicle", "--set", f"course={path}", "--out", tmp_path / "never")
    assert code == 2 and err.startswith("error: ") and f"{path}:10: wall values must be numbers" in err
    assert len(err.strip().splitlines()) == 1 and not (tmp_path / "never").exists()


@pytest.mark.parametrize("setting, message", [
    ("laps=0", "laps must be an integer in [1, 100]"),
    ("speed=0.5", "speed must be in (0, radius=0.4)"),
    ("colour=red", "has no option 'colour'"),
    ("start_jitter=3", "vehicle: start_jitter=3 would start the vehicle within its radius 0.4 of wall"),
    ("heading_jitter=-5", "vehicle: heading_jitter must be a number of degrees in [0, 180]"),
    ("heading_jitter=wide", "option 'heading_jitter' must be a finite number, got 'wide'"),
])
def test_bad_vehicle_options_are_one_line_errors(gaframe, tmp_path, setting, message):
    code, _, err = gaframe("run", "--env", "vehicle", "--set", setting, "--out", tmp_path / "never")
    assert code == 2 and message in err and len(err.strip().splitlines()) == 1


def test_a_population_too_large_for_memory_is_refused_before_allocating(gaframe, tmp_path):
    code, _, err = gaframe("run", "--env", "vehicle", "--population", "2000000000", "--out", tmp_path / "never")
    assert code == 2 and "GiB" in err and "use a smaller population" in err
    assert not (tmp_path / "never").exists()
