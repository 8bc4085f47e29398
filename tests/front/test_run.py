"""`gaframe run`, `resume`, `show`, `eval`, `plugins` as a user calls them."""

import csv
import json
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

from gaframe import __version__ as KERNEL_VERSION

FAST = ("--env", "echo", "--evaluator", "serial", "--population", "30", "--quiet")


def run_dir_files(path: Path) -> set[str]:
    return {p.name for p in path.iterdir()}


def test_run_writes_the_run_directory(echo_plugin, gaframe, tmp_path):
    out = tmp_path / "run"
    result = gaframe("run", *FAST, "--seed", "3", "--out", out)
    assert result.code == 0, result.err
    assert {"config.toml", "history.csv", "result.json", "elitist.json", "checkpoint.npz"} <= run_dir_files(out)
    res = json.loads((out / "result.json").read_text())
    for key in ("best_fitness", "solved", "generation_solved", "generations", "evaluations", "seed",
                "wall_seconds", "versions"):
        assert key in res
    assert res["seed"] == 3
    assert res["versions"]["gaframe-echo"] == "0.4.0" and "gaframe-ga" in res["versions"]
    history = (out / "history.csv").read_text().splitlines()
    assert history[0] == "generation,best,mean,std,evaluations,round,seconds"
    assert len(history) - 1 == res["generations"]
    elitist = json.loads((out / "elitist.json").read_text())
    assert len(elitist["bits"]) == 2**3 * 2
    assert elitist["entries"] == 8 and not elitist["table_slimmed"] and len(elitist["table"]) == 8
    assert all(entry["perception"] == f"code {int(key, 2)}" for key, entry in elitist["table"].items())
    assert res["solved"] and res["best_fitness"] == 1.0
    names = ["zero", "one", "two", "three"]
    used = {key: entry for key, entry in elitist["table"].items() if entry["used"]}
    assert used and elitist["used_entries"] == len(used)
    for key, entry in used.items():  # every rule the solved elitist used is right: code % 4
        assert entry["actions"] == [names[int(key, 2) % 4]]


def test_the_resolved_config_repeats_the_run_exactly(echo_plugin, gaframe, tmp_path):
    first, second = tmp_path / "a", tmp_path / "b"
    assert gaframe("run", *FAST, "--generations", "8", "--target", "0.99", "--out", first).code == 0
    config = tomllib.loads((first / "config.toml").read_text())
    assert config["seed"] >= 0 and config["perception"] == "gaframe-echo:echo-code"  # drawn, recorded, qualified
    assert gaframe("run", "--config", first / "config.toml", "--out", second, "--quiet").code == 0
    strip = lambda p: [{k: v for k, v in row.items() if k != "seconds"}  # noqa: E731 - all but the wall time
                       for row in csv.DictReader((p / "history.csv").read_text().splitlines())]
    assert strip(first) == strip(second)
    assert (first / "elitist.json").read_text() == (second / "elitist.json").read_text()


def test_processes_give_the_same_result_as_serial(echo_plugin, gaframe, tmp_path):
    args = ("--env", "echo", "--population", "40", "--generations", "5", "--seed", "11", "--quiet")
    assert gaframe("run", *args, "--evaluator", "serial", "--out", tmp_path / "s").code == 0
    assert gaframe("run", *args, "--evaluator", "processes", "--set", "evaluator.workers=2",
                   "--out", tmp_path / "p").code == 0
    s = json.loads((tmp_path / "s" / "elitist.json").read_text())
    p = json.loads((tmp_path / "p" / "elitist.json").read_text())
    assert s == p
    cols = lambda d: [line.split(",")[:5] for line in (d / "history.csv").read_text().splitlines()]
    assert cols(tmp_path / "s") == cols(tmp_path / "p")


def test_the_pool_plays_samples_of_the_population_the_largest_first_and_gives_each_row_back(echo_plugin):
    from gaframe.runtime.config import RunConfig
    from gaframe.runtime.evaluators import ProcessEvaluator, SerialEvaluator, spread, stretches
    from gaframe.runtime.problem import Problem

    order = spread(100)
    assert sorted(order.tolist()) == list(range(100))
    chunks = stretches(100, 4)
    sizes = [stop - start for start, stop in chunks]
    assert chunks[0][0] == 0 and chunks[-1][1] == 100 and sizes == sorted(sizes, reverse=True)
    assert sum(sizes) == 100 and sizes[0] >= 2.5 * sizes[-1]
    for start, stop in chunks:  # each chunk holds about its share of the population's front half
        assert 0.35 < np.mean(order[start:stop] < 50) < 0.65
    assert stretches(3, 8) == [(0, 1), (1, 2), (2, 3)]  # never an empty chunk
    problem = Problem.of(RunConfig(env="echo", evaluator="serial").resolved())
    genomes = problem.task().layout.random(37, np.random.default_rng(2))
    wants = ("behaviour", "usage", "info")
    fitness, outcome = SerialEvaluator(problem).outcome(genomes, 5, wants)
    pool = ProcessEvaluator(problem, workers=2)
    try:
        np.testing.assert_array_equal(pool.evaluate(genomes, 5), fitness)
        pooled, seen = pool.outcome(genomes, 5, wants)
    finally:
        pool.close()
    np.testing.assert_array_equal(pooled, fitness)
    np.testing.assert_array_equal(seen.behaviour, outcome.behaviour)
    np.testing.assert_array_equal(seen.usage, outcome.usage)
    assert seen.info.keys() == outcome.info.keys() and outcome.info
    for key in outcome.info:
        np.testing.assert_array_equal(seen.info[key], outcome.info[key])


def test_resume_continues_exactly_where_the_run_stopped(echo_plugin, gaframe, tmp_path):
    args = (*FAST, "--seed", "5", "--target", "1.0")
    assert gaframe("run", *args, "--generations", "3", "--out", tmp_path / "cut").code == 0
    assert gaframe("resume", tmp_path / "cut", "--generations", "7", "--quiet").code == 0
    assert gaframe("run", *args, "--generations", "7", "--out", tmp_path / "whole").code == 0
    cols = lambda d: [line.split(",")[:5] for line in (d / "history.csv").read_text().splitlines()]
    assert cols(tmp_path / "cut") == cols(tmp_path / "whole")
    assert (tmp_path / "cut" / "elitist.json").read_text() == (tmp_path / "whole" / "elitist.json").read_text()


def test_from_seeds_the_population_with_the_elitist(echo_plugin, gaframe, tmp_path):
    assert gaframe("run", *FAST, "--seed", "1", "--generations", "30", "--out", tmp_path / "a").code == 0
    first = json.loads((tmp_path / "a" / "result.json").read_text())
    assert gaframe("run", *FAST, "--seed", "2", "--generations", "1", "--from", tmp_path / "a",
                   "--out", tmp_path / "b").code == 0
    second = json.loads((tmp_path / "b" / "history.csv").read_text().splitlines()[1].split(",")[1])
    # the elitist plays episodes with another seed, so it scores near but not exactly its old best
    assert second >= first["best_fitness"] - 0.3


def test_show_and_eval_read_a_finished_run(echo_plugin, gaframe, tmp_path):
    out = tmp_path / "run"
    assert gaframe("run", *FAST, "--seed", "4", "--out", out).code == 0
    shown = gaframe("show", out)
    assert shown.code == 0 and "best fitness" in shown.out and "code 5 ->" in shown.out
    evaluated = gaframe("eval", out, "--set", "length=40")
    assert evaluated.code == 0
    assert "in 40 steps" in evaluated.out and evaluated.out.strip().splitlines()[-1].startswith("fitness ")


def test_plugins_lists_components_with_their_distributions(echo_plugin, gaframe):
    out = gaframe("plugins").out
    assert "boltzmann   gaframe-echo 0.4.0" in out
    assert "tournament  gaframe-selection 0.1.0" in out
    assert f"serial     gaframe {KERNEL_VERSION}" in out


def test_a_third_party_selection_is_used_without_touching_the_kernel(echo_plugin, tmp_path):
    """The console script, in a new process, finds the pip-installed distribution."""
    gaframe_exe = Path(sys.executable).with_name("gaframe")
    done = subprocess.run([str(gaframe_exe), "run", "--env", "echo", "--selection", "boltzmann",
                           "--set", "selection.temperature=0.05", "--evaluator", "serial",
                           "--seed", "2", "--out", str(tmp_path / "r")], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert "best fitness" in done.stdout
    config = tomllib.loads((tmp_path / "r" / "config.toml").read_text())
    assert config["selection"] == "boltzmann" and config["options"]["selection"]["temperature"] == 0.05


@pytest.mark.parametrize("args, message", [
    (("--env", "ecko"), "Did you mean 'echo'?"),
    (("--env", "echo", "--selection", "tournamet"), "Did you mean 'tournament'?"),
    (("--env", "echo", "--mutation-rate", "1.5"), "mutation-rate must be a number in [0, 1]"),
    (("--env", "echo", "--crossover-rate", "-0.1"), "crossover-rate must be a number in [0, 1]"),
    (("--env", "echo", "--population", "1"), "population must be an integer >= 2"),
    (("--env", "echo", "--elitism", "100"), "elitism must be below the population"),
    (("--env", "echo", "--population", "many"), "'many' is not a valid integer"),
    (("--env", "echo", "--set", "lenght=3"), "Did you mean 'length'?"),
    (("--env", "echo", "--set", "nonsense"), "--set takes KEY=VALUE"),
    (("--env", "echo", "--set", "select.size=2"), "unknown option kind 'select'"),
    (("--env", "echo", "--from", "nowhere"), "is not a run directory"),
    ((), "no environment given"),
])
def test_bad_input_gets_one_line_exit_2_and_writes_nothing(echo_plugin, gaframe, tmp_path, args, message):
    out = tmp_path / "never"
    result = gaframe("run", *args, "--out", out)
    assert result.code == 2
    assert result.err.startswith("error: ") and message in result.err
    assert len(result.err.strip().splitlines()) == 1 and "Traceback" not in result.err
    assert not out.exists()


@pytest.mark.parametrize("text, message", [
    ('env = "echo"\npopulaton = 50\n', "unknown key 'populaton'. Did you mean 'population'?"),
    ('env = "echo"\npopulation = \n', "not valid TOML"),
    ('env = "echo"\n[options.selektion]\nsize = 2\n', "unknown option kind 'selektion'"),
])
def test_a_bad_config_file_is_refused(echo_plugin, gaframe, tmp_path, text, message):
    config = tmp_path / "bad.toml"
    config.write_text(text)
    result = gaframe("run", "--config", config, "--out", tmp_path / "never")
    assert result.code == 2 and message in result.err
    assert not (tmp_path / "never").exists()


def test_an_existing_out_directory_is_never_touched(echo_plugin, gaframe, tmp_path):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("keep me")
    result = gaframe("run", *FAST, "--out", out)
    assert result.code == 2 and "already exists" in result.err
    assert run_dir_files(out) == {"notes.txt"} and (out / "notes.txt").read_text() == "keep me"


def test_help_shows_the_defaults(gaframe):
    out = " ".join(gaframe("run", "--help").out.split())
    for fragment in ("--population", "default: 100", "default: 0.9", "default: 0.05", "--series-length"):
        assert fragment in out


def test_observer_hooks_see_every_generation_and_can_stop_the_run(echo_plugin, tmp_path):
    from gaframe import hookimpl
    from gaframe.runtime.config import RunConfig
    from gaframe.runtime.registry import get_registry
    from gaframe.runtime.run import Run

    seen = []

    class Observer:
        @hookimpl
        def gaframe_run_started(self, run):
            seen.append("started")

        @hookimpl
        def gaframe_generation_done(self, run, stats):
            seen.append(stats.generation)
            return stats.generation >= 3

        @hookimpl
        def gaframe_run_finished(self, run, result):
            seen.append(("finished", result.generations))

    registry = get_registry()
    registry.manager.register(Observer(), name="observer")
    try:
        config = RunConfig(env="echo", evaluator="serial", population=20, target=1.0, seed=1)
        result = Run(config, tmp_path / "r", registry=registry).execute()
    finally:
        registry.manager.unregister(name="observer")
    assert seen == ["started", 1, 2, 3, ("finished", 3)] and result.generations == 3


def test_fitness_is_cached_for_a_deterministic_game_only(echo_plugin, tmp_path):
    from gaframe.runtime.config import RunConfig
    from gaframe.runtime.run import Run

    config = RunConfig(env="echo", evaluator="serial", population=20, generations=3, seed=1, target=1.0)
    result = Run(config, tmp_path / "r").execute()
    assert result.evaluations == 60  # echo is not deterministic: every genome is played every time
    assert np.isfinite(result.best_fitness)


def test_a_third_party_engine_and_crossover_plug_in(echo_plugin, gaframe, tmp_path):
    from gaframe.testing import check_plugin

    check_plugin("crossover", "hux")
    out = tmp_path / "r"
    result = gaframe("run", *FAST, "--engine", "random-search", "--seed", "1", "--generations", "5",
                     "--out", out)
    assert result.code == 0, result.err
    assert json.loads((out / "result.json").read_text())["versions"]["gaframe-echo"] == "0.4.0"
    result = gaframe("run", *FAST, "--crossover", "hux", "--seed", "1", "--out", tmp_path / "h")
    assert result.code == 0 and json.loads((tmp_path / "h" / "result.json").read_text())["solved"]


def test_plot_draws_the_fitness_curves_and_keeps_existing_files(echo_plugin, gaframe, tmp_path):
    for name in ("a", "b"):
        assert gaframe("run", *FAST, "--seed", name == "a" and "1" or "2", "--out", tmp_path / name).code == 0
    result = gaframe("plot", tmp_path / "a", tmp_path / "b")
    png = tmp_path / "a" / "fitness.png"
    assert result.code == 0 and png.read_bytes()[:4] == b"\x89PNG"
    again = gaframe("plot", tmp_path / "a")
    assert again.code == 2 and "already exists" in again.err


def test_resuming_a_solved_run_changes_nothing(echo_plugin, gaframe, tmp_path):
    out = tmp_path / "run"
    assert gaframe("run", *FAST, "--seed", "1", "--out", out).code == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    result = gaframe("resume", out, "--generations", "200")
    assert result.code == 0 and "already solved" in result.out
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


@pytest.mark.parametrize("kind, name", [
    ("environment", "echo"), ("perception", "echo-code"), ("codec", "echo-actions"), ("fitness", "echo-score"),
    ("selection", "boltzmann"), ("engine", "random-search"), ("crossover", "hux"),
])
def test_every_component_of_the_tutorial_plugin_passes_the_kit(echo_plugin, kind, name):
    from gaframe.testing import check_plugin

    check_plugin(kind, name)


def test_the_kit_checks_the_kernels_own_evaluators_and_the_ga(echo_plugin):
    from gaframe.testing import check_plugin

    for kind, name in (("evaluator", "serial"), ("engine", "generational"), ("engine", "random-sampling"),
                       ("engine", "crowding"), ("engine", "restricted-tournament"), ("mutation", "bitflip"),
                       ("mutation", "entry"), ("crossover", "uniform"), ("selection", "tournament")):
        check_plugin(kind, name, **({"env": "echo"} if kind == "evaluator" else {}))
    check_plugin("evaluator", "processes", env="echo", workers=2)


def test_a_noisy_game_reports_validation_fitness_and_a_fixed_one_is_cached(echo_plugin, gaframe, tmp_path):
    noisy = gaframe("run", *FAST, "--seed", "2", "--generations", "4", "--target", "1.0", "--validation", "50",
                    "--out", tmp_path / "noisy")
    assert noisy.code == 0, noisy.err
    res = json.loads((tmp_path / "noisy" / "result.json").read_text())
    assert res["validation_evaluations"] == 50 and 0 <= res["validation_fitness"] <= 1
    assert not res["deterministic"] and res["evaluations"] == 30 * res["generations"]
    shown = gaframe("show", tmp_path / "noisy").out
    assert f"validation fitness {res['validation_fitness']:.4f} on 50 held-out evaluations" in shown
    fixed = gaframe("run", *FAST, "--seed", "2", "--generations", "6", "--set", "fixed=true",
                    "--out", tmp_path / "fixed")
    assert fixed.code == 0, fixed.err
    res = json.loads((tmp_path / "fixed" / "result.json").read_text())
    assert res["deterministic"] and res["validation_fitness"] is None
    assert res["evaluations"] < 30 * res["generations"]  # the elite and unchanged children are not replayed


@pytest.mark.filterwarnings("ignore:.*playing one episode at a time")
def test_the_default_evaluator_is_the_fastest_here_for_the_task(echo_plugin, tmp_path):
    from gaframe.runtime.config import RunConfig
    from gaframe.runtime.evaluators import free_cores
    from gaframe.runtime.run import Run

    assert Run(RunConfig(env="maze", seed=1)).config.evaluator == "serial"  # the batch path: no pool
    # slow Python episodes (about 5 s a generation here): a pool; a plain-Python game whose generation
    # takes milliseconds: no pool, whose start-up would cost more than the whole run
    assert Run(RunConfig(env="platformer", seed=1, rollout="reference", options={"env": {"level": "gauntlet"}})
               ).config.evaluator == ("processes" if free_cores() > 1 else "serial")
    assert Run(RunConfig(env="echo", seed=1)).config.evaluator == "serial"
    assert Run(RunConfig(env="echo", seed=1, options={"env": {"length": 20000}})).config.evaluator == (
        "processes" if free_cores() > 1 else "serial")
    assert Run(RunConfig(env="maze", seed=1, evaluator="processes")).config.evaluator == "processes"


def test_the_kit_catches_an_evaluator_that_ignores_the_seed(echo_plugin):
    from gaframe.runtime.config import RunConfig
    from gaframe.runtime.evaluators import SerialEvaluator
    from gaframe.runtime.problem import Problem
    from gaframe.testing import check_evaluator

    class SeedZero(SerialEvaluator):
        def evaluate(self, genomes, seed):
            return super().evaluate(genomes, 0)

    problem = Problem.of(RunConfig(env="echo", evaluator="serial").resolved())
    check_evaluator(SerialEvaluator(problem), problem)
    with pytest.raises(AssertionError, match=r"evaluate\(genomes, 7\) differs from the serial evaluation"):
        check_evaluator(SeedZero(problem), problem)


def test_a_run_stopped_before_its_first_checkpoint_is_started_afresh_by_resume(echo_plugin, gaframe,
                                                                                  tmp_path):
    out = tmp_path / "run"
    assert gaframe("run", *FAST, "--seed", "1", "--generations", "2", "--out", out).code == 0
    for name in ("checkpoint.npz", "history.csv", "result.json", "elitist.json"):
        (out / name).unlink(missing_ok=True)  # as a kill during generation 1 leaves it
    shown = gaframe("show", out)
    assert shown.code == 0 and "stopped before its first generation finished" in shown.out
    assert f"gaframe resume {out} starts it afresh" in shown.out
    assert gaframe("resume", out, "--quiet").code == 0  # as it says: the run from config.toml, in place
    assert gaframe("run", "--config", out / "config.toml", "--quiet", "--out", tmp_path / "again").code == 0
    assert (out / "elitist.json").read_text() == (tmp_path / "again" / "elitist.json").read_text()


def test_sigterm_is_handled_like_ctrl_c_and_the_run_resumes(tmp_path):
    import signal
    import time

    out = tmp_path / "run"
    gaframe_exe = Path(sys.executable).with_name("gaframe")
    args = ["--env", "maze", "-m", "1", "--rollout", "reference", "--evaluator", "serial", "--seed", "4"]
    proc = subprocess.Popen([str(gaframe_exe), "run", *args, "--generations", "1000", "--quiet", "--out", str(out)],
                            stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 60
    while not (out / "checkpoint.npz").exists() and time.time() < deadline:
        time.sleep(0.05)
    time.sleep(0.3)
    proc.send_signal(signal.SIGTERM)
    err = proc.communicate(timeout=30)[1]
    assert proc.returncode == 143, err
    assert err.strip().splitlines()[-1] == (f"terminated: the checkpoint in {out} holds the last finished generation; "
                                            f"continue with: gaframe resume {out}")
    assert "Traceback" not in err
    from gaframe.runtime.directory import RunDirectory

    done = RunDirectory.open(out).read_checkpoint()[1]["engine"]["generation"]
    resumed = subprocess.run([str(gaframe_exe), "resume", str(out), "--generations", str(done + 2), "--quiet"],
                             capture_output=True, text=True)
    assert resumed.returncode == 0, resumed.stderr
    assert json.loads((out / "result.json").read_text())["generations"] == done + 2


def test_resume_writes_the_files_a_kill_after_the_last_checkpoint_left_out(echo_plugin, gaframe, tmp_path):
    out = tmp_path / "run"
    assert gaframe("run", *FAST, "--seed", "1", "--out", out).code == 0  # solves
    whole = {name: (out / name).read_text() for name in ("result.json", "elitist.json")}
    for name in whole:
        (out / name).unlink()
    assert "unfinished" in gaframe("show", out).out
    result = gaframe("resume", out, "--quiet")
    assert result.code == 0, result.err
    assert (out / "elitist.json").read_text() == whole["elitist.json"]
    assert json.loads((out / "result.json").read_text())["best_fitness"] == json.loads(whole["result.json"])["best_fitness"]
    assert "already solved" in gaframe("resume", out).out  # and now there is nothing left to do


def test_one_writer_per_run_directory_and_a_dead_writers_lock_is_no_obstacle(tmp_path):
    import signal
    import time

    out = tmp_path / "run"
    gaframe_exe = Path(sys.executable).with_name("gaframe")
    args = ["--env", "maze", "-m", "1", "--rollout", "reference", "--evaluator", "serial", "--seed", "4"]
    assert subprocess.run([str(gaframe_exe), "run", *args, "--generations", "2", "--quiet", "--out", str(out)]).returncode == 0
    first = subprocess.Popen([str(gaframe_exe), "resume", str(out), "--generations", "1000", "--quiet"],
                             stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 60
    while "pid" not in ((out / ".lock").read_text() if (out / ".lock").exists() else "") and time.time() < deadline:
        time.sleep(0.05)
    time.sleep(0.5)
    second = subprocess.run([str(gaframe_exe), "resume", str(out), "--generations", "2000", "--quiet"],
                            capture_output=True, text=True)
    errors = [line for line in second.stderr.splitlines() if line.startswith("error: ")]
    assert second.returncode == 2 and len(errors) == 1 and f"is being written by pid {first.pid} on " in errors[0]
    first.send_signal(signal.SIGKILL)  # a writer that dies holds nothing: the kernel drops its lock
    first.wait(timeout=30)
    from gaframe.runtime.directory import RunDirectory

    done = RunDirectory.open(out).read_checkpoint()[1]["engine"]["generation"]
    third = subprocess.run([str(gaframe_exe), "resume", str(out), "--generations", str(done + 1), "--quiet"],
                           capture_output=True, text=True)
    assert third.returncode == 0, third.stderr
    assert json.loads((out / "result.json").read_text())["generations"] == done + 1


def test_resume_refuses_a_config_edited_since_the_checkpoint_and_records_generations_once_it_plays(
        echo_plugin, gaframe, tmp_path):
    out = tmp_path / "run"
    assert gaframe("run", "--env", "maze", "-m", "1", "--evaluator", "serial", "--seed", "2", "--generations", "3",
                   "--quiet", "--out", out).code == 0
    config = (out / "config.toml").read_text()
    (out / "config.toml").write_text(config.replace("population = 100", "population = 90"))
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    refused = gaframe("resume", out, "--generations", "5")
    assert refused.code == 2 and "population changed since the checkpoint was written" in refused.err
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before  # nothing written, config.toml as edited
    (out / "config.toml").write_text(config + '\n[options.env]\nmap = "rooms"\n')
    refused = gaframe("resume", out, "--generations", "5")
    assert refused.code == 2 and "options.env.map changed since the checkpoint" in refused.err
    (out / "config.toml").write_text(config)
    assert gaframe("resume", out, "--generations", "5", "--quiet").code == 0
    assert "generations = 5" in (out / "config.toml").read_text()


@pytest.mark.parametrize("args, message", [
    (("--env", "vehicle", "--set", "laps=two"), "environment 'vehicle': option 'laps' must be an integer, got 'two'"),
    (("--env", "vehicle", "--set", "sensor_range=nan"), "option 'sensor_range' must be a finite number, got nan"),
    (("--env", "maze", "--set", "selection.size=2.5"), "selection 'tournament': option 'size' must be an integer"),
    (("--env", "maze", "--evaluator", "processes", "--set", "evaluator.workers=x"),
     "evaluator 'processes': option 'workers' must be an integer, got 'x'"),
    (("--env", "maze", "--set", "map=3"), "unknown map '3'"),  # a scenario name: the kernel reads it as text
])
def test_an_option_of_the_wrong_type_is_one_line_before_anything_runs(gaframe, tmp_path, args, message):
    result = gaframe("run", *args, "--out", tmp_path / "never")
    assert result.code == 2 and message in result.err and len(result.err.strip().splitlines()) == 1
    assert not (tmp_path / "never").exists()


def test_a_list_option_is_checked_item_by_item_against_the_default():
    from gaframe import GaframeError
    from gaframe.runtime.registry import check_option_type

    check_option_type("perception 'p'", "bits", [2, 1, 3], 1)  # a value per dimension
    with pytest.raises(GaframeError, match="option 'bits' must be an integer, got 'two'"):
        check_option_type("perception 'p'", "bits", [2, "two"], 1)
    check_option_type("environment 'e'", "course", ["oval", "pillars"], "oval")


def test_a_warning_of_several_lines_is_shown_as_one(capsys):
    import warnings

    from gaframe.cli import _one_line_warning

    _one_line_warning(UserWarning("Port 8787 is already in use.\nPerhaps you already have a cluster running?\n"
                                  "Hosting the HTTP server on port 44969 instead\n"), UserWarning, "x.py", 1)
    assert capsys.readouterr().err == ("warning: Port 8787 is already in use. Perhaps you already have a cluster "
                                       "running? Hosting the HTTP server on port 44969 instead\n")
    with warnings.catch_warnings():
        warnings.showwarning = _one_line_warning
        warnings.warn("one line", UserWarning, stacklevel=1)
    assert capsys.readouterr().err == "warning: one line\n"
