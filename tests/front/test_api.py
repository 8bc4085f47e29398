"""The Python API as a script or a notebook uses it: evolve, open_run, save, resume, policies, ask/tell."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys

import numpy as np
import pytest

import gaframe
from gaframe import GaframeError, TableLayout
from gaframe.testing import invoke

MAZE = dict(evaluator="serial", series_length=5, generations=12, population=40)


def columns(history):
    return [(h["generation"], h["best"], h["mean"], h["std"], h["evaluations"]) for h in history]


def csv_columns(path):
    lines = (path / "history.csv").read_text().splitlines()[1:]
    return [tuple(line.split(",")[:5]) for line in lines]


def test_evolve_is_gaframe_run_with_the_same_names_and_writes_nothing(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    result = gaframe.evolve("maze", seed=4, map="rooms", selection="rank", **MAZE)
    assert list(tmp_path.iterdir()) == []  # no run directory unless asked
    cli = invoke("run", "--env", "maze", "--seed", "4", "--set", "map=rooms", "--selection", "rank",
                  "--evaluator", "serial", "-m", "5", "--generations", "12", "--population", "40", "--quiet",
                  "--out", tmp_path / "cli")
    assert cli.code == 0, cli.err
    assert [tuple(f"{v:.6g}" if isinstance(v, float) else str(v) for v in row) for row in columns(result.history)] \
        == csv_columns(tmp_path / "cli")
    res = json.loads((tmp_path / "cli" / "result.json").read_text())
    assert (result.best_fitness, result.solved, result.generations) == (res["best_fitness"], res["solved"],
                                                                        res["generations"])
    elitist = json.loads((tmp_path / "cli" / "elitist.json").read_text())
    assert result.elitist.rules() == elitist["rules"]
    assert "".join(map(str, result.elitist.bits)) == elitist["bits"]


def test_the_config_repeats_the_run_exactly():
    first = gaframe.evolve("maze", seed=9, options={"selection": {"size": 5}}, **MAZE)
    assert first.config["options"]["selection"] == {"size": 5} and first.config["seed"] == 9
    again = gaframe.evolve(**first.config)
    assert columns(again.history) == columns(first.history)
    assert np.array_equal(again.elitist.bits, first.elitist.bits)


def test_open_run_of_a_cli_run_is_the_object_evolve_returns(tmp_path):
    evolved = gaframe.evolve("maze", seed=2, out=tmp_path / "run", **MAZE)
    assert evolved.directory == tmp_path / "run" and (tmp_path / "run" / "trajectory.png").exists()
    opened = gaframe.open_run(tmp_path / "run")
    for name in ("best_fitness", "solved", "generation_solved", "generations", "evaluations", "config",
                 "scenario_fitness", "evaluation_path"):
        assert getattr(opened, name) == getattr(evolved, name), name
    assert columns(opened.history) == columns(evolved.history)  # the checkpoint keeps the exact values
    assert np.array_equal(opened.elitist.bits, evolved.elitist.bits)
    assert opened.elitist.rules() == evolved.elitist.rules()


def test_save_writes_what_the_cli_writes_and_never_over_a_directory(tmp_path):
    result = gaframe.evolve("maze", seed=3, **MAZE)
    path = result.save(tmp_path / "saved")
    cli = invoke("run", "--env", "maze", "--seed", "3", "--evaluator", "serial", "-m", "5", "--generations", "12",
                  "--population", "40", "--quiet", "--out", tmp_path / "cli")
    assert cli.code == 0
    backup = {"checkpoint.prev.npz"}  # the CLI's run also kept the checkpoint before its last one
    assert {p.name for p in path.iterdir()} == {p.name for p in (tmp_path / "cli").iterdir()} - backup
    assert (path / "elitist.json").read_text() == (tmp_path / "cli" / "elitist.json").read_text()
    assert (path / "config.toml").read_text() == (tmp_path / "cli" / "config.toml").read_text()
    saved, cli_result = (json.loads((d / "result.json").read_text()) for d in (path, tmp_path / "cli"))
    for key in ("directory", "wall_seconds"):
        saved.pop(key), cli_result.pop(key)
    assert saved == cli_result
    resumed = invoke("resume", path, "--generations", "14", "--quiet")  # a saved run is a run directory
    assert resumed.code == 0, resumed.err
    with pytest.raises(GaframeError, match="already exists"):
        gaframe.evolve("maze", seed=3, **MAZE).save(tmp_path / "saved")


def test_resume_continues_exactly_in_memory_and_in_a_directory(tmp_path):
    whole = gaframe.evolve("maze", seed=6, **{**MAZE, "generations": 20})
    assert not whole.solved  # the comparison below needs all 20 generations
    cut = gaframe.evolve("maze", seed=6, **{**MAZE, "generations": 8})
    assert columns(cut.resume(generations=20).history) == columns(whole.history)
    gaframe.evolve("maze", seed=6, out=tmp_path / "r", **{**MAZE, "generations": 8})
    opened = gaframe.open_run(tmp_path / "r").resume(generations=20)
    assert [r[0] for r in columns(opened.history)] == list(range(1, 21))
    assert np.array_equal(opened.elitist.bits, whole.elitist.bits)
    with pytest.raises(GaframeError, match="already did 20 generations"):
        opened.resume(generations=10)


def test_on_generation_sees_each_generation_and_stops_the_run():
    seen = []
    result = gaframe.evolve("maze", seed=1, on_generation=lambda s: seen.append(s.best) or s.generation >= 3,
                            **MAZE)
    assert result.generations == 3 and seen == result.history.column("best")


def test_ctrl_c_stops_at_the_end_of_the_generation_and_returns_the_result():
    def interrupt(stats):
        if stats.generation == 2:
            os.kill(os.getpid(), signal.SIGINT)

    before = signal.getsignal(signal.SIGINT)
    result = gaframe.evolve("maze", seed=1, on_generation=interrupt, **MAZE)
    assert result.generations == 2 and result.elitist.rules()
    assert signal.getsignal(signal.SIGINT) is before  # the user's handler is back


def test_a_policy_plays_the_episode_the_run_played():
    from gaframe_maze.env import MazeEnv

    result = gaframe.evolve("maze", seed=5, **MAZE)
    policy, env = result.elitist.policy(), MazeEnv()
    obs, info = env.reset(seed=0)
    done = False
    while not done:
        obs, _, terminated, truncated, info = env.step(policy(obs))
        done = terminated or truncated
        if info.get("interrupt"):
            policy.reset()  # an item collected: the series is cut, as the kernel's rollout does
    played = result.elitist.play()
    assert (info["collected"], env.t) == (played.episodes[0].info["collected"], played.episodes[0].steps)
    assert result.elitist.play(map="rooms").names == ["map rooms"]


def test_make_engine_ask_tell_solves_onemax_with_a_users_own_function():
    layout = TableLayout(n=6, k=1, m=1)  # 64 bits
    engine = gaframe.make_engine(layout, population=50, mutation_rate=1 / 64, seed=1)
    for _ in range(300):
        genomes = engine.ask()
        fitness = genomes.mean(axis=1)
        if fitness.max() == 1.0:
            break
        engine.tell(fitness)
    assert fitness.max() == 1.0 and layout.decode(genomes).shape == (50, 64, 1)
    other = gaframe.make_engine(layout, population=50, seed=1, selection="rank", mutation="entry")
    assert other.ask().shape == (50, 64)


def test_a_result_shows_its_curve_rules_and_picture_in_a_notebook():
    result = gaframe.evolve("maze", seed=1, **MAZE)
    page = result._repr_html_()
    assert "<svg" in page and page.count("<polyline") == 2
    assert all(rule.replace(">", "&gt;") in page for rule in result.elitist.rules())
    assert "data:image/png;base64," in page
    assert "best_fitness=" in repr(result)


def test_history_to_pandas_or_a_clear_error():
    result = gaframe.evolve("maze", seed=1, **{**MAZE, "generations": 3})
    try:
        import pandas  # noqa: F401
    except ImportError:
        with pytest.raises(GaframeError, match="needs pandas"):
            result.history.to_pandas()
    else:
        frame = result.history.to_pandas()
        assert list(frame["generation"]) == [1, 2, 3]


def test_a_noisy_game_reports_its_validation_fitness(echo_plugin):
    result = gaframe.evolve("echo", seed=2, evaluator="serial", population=30, generations=4, validation=40)
    assert 0 <= result.validation_fitness <= 1
    assert gaframe.evolve("maze", seed=1, **{**MAZE, "generations": 2}).validation_fitness is None


def test_a_mistake_is_the_same_one_line_error_as_on_the_command_line():
    with pytest.raises(GaframeError, match="Did you mean 'tournament'"):
        gaframe.evolve("maze", selection="tournamnet")
    with pytest.raises(GaframeError, match="has no option 'mapp'. Did you mean 'map'"):
        gaframe.evolve("maze", mapp="rooms")


def test_a_policy_gives_codes_for_a_discrete_action_space_and_actions_for_the_game():
    from gaframe_vehicle.components import Steering
    from gaframe_vehicle.env import VehicleEnv

    result = gaframe.evolve("vehicle", seed=2, course="pillars", evaluator="serial", generations=5)
    by_action, by_code, env = result.elitist.policy(), result.elitist.policy(), VehicleEnv(course="pillars")
    observation, _ = env.reset(seed=0)
    for _ in range(30):
        code = by_code.code(observation)
        assert 0 <= code < 4 and Steering().decode(code) == by_action(observation)
        observation, _, terminated, truncated, _ = env.step(Steering().decode(code))
        if terminated or truncated:
            break


UNGUARDED = '''import gaframe
result = gaframe.evolve("maze", seed=1, generations=2, population=20, evaluator="processes")
print("done", result)
'''


def test_a_script_without_the_main_guard_is_told_so_in_one_line(tmp_path):
    # each spawned worker imports the script again and would start the run again: the workers end
    # quietly, and the script's own run says what to write, instead of a traceback from every worker
    script = tmp_path / "unguarded.py"
    script.write_text(UNGUARDED)
    done = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert done.returncode == 1 and "done" not in done.stdout
    last = done.stderr.strip().splitlines()[-1]
    assert "evaluator 'processes' (gaframe" in last and 'put the run under if __name__ == "__main__":' in last
    assert "RuntimeError" not in done.stderr and "BrokenProcessPool" not in done.stderr
    assert len(done.stderr.splitlines()) < 20
    guarded = tmp_path / "guarded.py"
    guarded.write_text("if __name__ == '__main__':\n" + "".join(f"    {line}\n" for line in UNGUARDED.splitlines()))
    done = subprocess.run([sys.executable, str(guarded)], capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert done.returncode == 0 and done.stdout.startswith("done Result(maze"), done.stderr
