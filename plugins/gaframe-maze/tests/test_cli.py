"""`gaframe run --env maze` as a user runs it."""

import json

import pytest

PAPER = ("--population", "100", "--crossover-rate", "0.9", "--mutation-rate", "0.05", "--generations", "100")


def test_series_of_five_solve_the_default_map(gaframe, tmp_path):
    out = tmp_path / "run"
    code, _, err = gaframe("run", "--env", "maze", "-m", "5", *PAPER, "--seed", "0", "--evaluator", "serial",
                           "--out", out, "--quiet")
    assert code == 0, err
    assert json.loads((out / "result.json").read_text())["solved"]
    elitist = json.loads((out / "elitist.json").read_text())
    assert elitist["layout"] == {"n": 4, "k": 2, "m": 5}
    used = [e for e in elitist["table"].values() if e["used"]]
    assert used and all(len(e["series"]) == 5 and set(e["series"]) <= set("↑→↓←") for e in used)
    assert any(rule.startswith("item ") and "(dx=" in rule for rule in elitist["rules"])
    assert (out / "trajectory.png").read_bytes()[:4] == b"\x89PNG"


def test_iterated_learning_starts_from_the_previous_elitist(gaframe, tmp_path):
    first, second = tmp_path / "a", tmp_path / "b"
    assert gaframe("run", "--env", "maze", "--seed", "2", "--generations", "15", "--evaluator", "serial",
                   "--out", first, "--quiet").code == 0
    best = json.loads((first / "result.json").read_text())["best_fitness"]
    assert gaframe("run", "--env", "maze", "--seed", "3", "--generations", "5", "--from", first,
                   "--evaluator", "serial", "--out", second, "--quiet").code == 0
    generation_one = float((second / "history.csv").read_text().splitlines()[1].split(",")[1])
    assert generation_one >= round(best, 6) - 1e-9  # deterministic: the elitist scores the same again


def test_from_a_run_with_another_layout_is_refused(gaframe, tmp_path):
    assert gaframe("run", "--env", "maze", "-m", "2", "--generations", "1", "--evaluator", "serial",
                   "--out", tmp_path / "m2", "--quiet").code == 0
    code, _, err = gaframe("run", "--env", "maze", "-m", "4", "--from", tmp_path / "m2", "--out", tmp_path / "x")
    assert code == 2 and "its elitist has 64 bits, this run's table needs 128" in err
    assert not (tmp_path / "x").exists()


def test_a_generated_map_and_eval_on_another(gaframe, tmp_path):
    out = tmp_path / "run"
    assert gaframe("run", "--env", "maze", "--set", "map=generated", "--set", "map_seed=3", "--generations", "3",
                   "--evaluator", "serial", "--out", out, "--quiet").code == 0
    code, printed, err = gaframe("eval", out, "--set", "map=rooms")
    assert code == 0, err
    assert printed.startswith("map rooms: fitness ")


def png_size(path) -> tuple[int, int]:
    """Width and height from a PNG's IHDR chunk."""
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    return int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")


def test_train_on_two_maps_then_eval_on_a_third(gaframe, tmp_path):
    out = tmp_path / "run"
    assert gaframe("run", "--env", "maze", "--set", "map=default,rooms", "--seed", "1", "--generations", "3",
                   "--evaluator", "serial", "--out", out, "--quiet").code == 0
    assert len(json.loads((out / "result.json").read_text())["scenario_fitness"]) == 2
    code, printed, err = gaframe("eval", out)
    assert code == 0, err
    assert [line.split(":")[0] for line in printed.strip().splitlines()[:2]] == ["map default", "map rooms"]
    code, printed, err = gaframe("eval", out, "--set", "map=spiral", "--png", tmp_path / "spiral.png")
    assert code == 0, err
    assert printed.startswith("map spiral: fitness ")
    # the run's picture has a panel per map, one under the other: twice as high as the one-map picture
    (width, height), (one_width, one_height) = png_size(out / "trajectory.png"), png_size(tmp_path / "spiral.png")
    assert width == one_width and height == 2 * one_height


def test_aggregate_min_is_the_least_map_fitness(gaframe, tmp_path):
    out = tmp_path / "run"
    code, _, err = gaframe("run", "--env", "maze", "--seed", "0", "--generations", "1", "--population", "20",
                           "--set", "map=default,rooms", "--set", "aggregate=min", "--evaluator", "serial",
                           "--out", out, "--quiet")
    assert code == 0, err
    result = json.loads((out / "result.json").read_text())
    fitness = result["scenario_fitness"]
    assert len(fitness) == 2 and min(fitness) < max(fitness)  # so the min is not the mean
    assert result["best_fitness"] == pytest.approx(min(fitness))


def test_aggregate_max_is_refused_in_one_line(gaframe, tmp_path):
    code, _, err = gaframe("run", "--env", "maze", "--set", "map=default,rooms", "--set", "aggregate=max",
                           "--out", tmp_path / "never")
    assert code == 2 and err.startswith("error: ") and "aggregate must be 'mean' or 'min', got 'max'" in err
    assert len(err.strip().splitlines()) == 1 and not (tmp_path / "never").exists()


def test_a_bad_map_file_is_a_one_line_error(gaframe, tmp_path):
    path = tmp_path / "bad.map"
    path.write_text("#####\n#S1?#\n#####\n")
    code, _, err = gaframe("run", "--env", "maze", "--set", f"map={path}", "--out", tmp_path / "never")
    assert code == 2 and f"{path}:2: unknown cell '?'" in err and len(err.strip().splitlines()) == 1


def test_a_run_interrupted_with_ctrl_c_resumes_to_the_same_result(gaframe, tmp_path):
    """Ctrl-C at any moment: one clear line, exit 130, and `resume` finishes it as if never cut."""
    import signal
    import subprocess
    import sys
    import time
    from pathlib import Path

    # one episode at a time: slow enough that Ctrl-C lands mid-run (checkpoints come at most once a second)
    args = ["run", "--env", "maze", "-m", "4", "--seed", "3", "--generations", "30", "--evaluator", "serial",
            "--rollout", "reference"]
    exe = str(Path(sys.executable).with_name("gaframe"))
    cut = tmp_path / "cut"
    proc = subprocess.Popen([exe, *args, "--out", str(cut)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    history = cut / "history.csv"
    deadline = time.time() + 60
    while time.time() < deadline and (not history.exists() or len(history.read_text().splitlines()) < 2):
        time.sleep(0.02)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    rows = len(history.read_text().splitlines()) - 1
    assert proc.returncode == 130, err
    last = err.strip().splitlines()[-1]  # warnings may come before it
    assert last.startswith("interrupted: ") and "gaframe resume" in last and "Traceback" not in err
    assert 1 <= rows < 30 and not (cut / "result.json").exists()
    assert gaframe("resume", cut, "--quiet").code == 0
    assert gaframe(*args, "--out", tmp_path / "whole", "--quiet").code == 0
    cols = lambda d: [r.split(",")[:5] for r in (d / "history.csv").read_text().splitlines()]
    assert cols(cut) == cols(tmp_path / "whole")
    assert (cut / "elitist.json").read_text() == (tmp_path / "whole" / "elitist.json").read_text()


def test_a_map_of_another_size_loads_with_a_one_line_warning(gaframe, tmp_path):
    path = tmp_path / "small.map"
    path.write_text("#######\n#S..1.#\n#######\n")
    code, _, err = gaframe("run", "--env", "maze", "--set", f"map={path}", "--generations", "2",
                           "--evaluator", "serial", "--out", tmp_path / "r", "--quiet")
    assert code == 0
    assert err.startswith("warning: ") and "is 7 x 3 cells; the paper's maps are 20 x 10" in err
    assert (tmp_path / "r" / "result.json").exists()
