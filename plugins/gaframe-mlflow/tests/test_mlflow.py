"""``--track mlflow``: real runs logged to a real MLflow store, read back with MLflow's own client."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest
from mlflow.tracking import MlflowClient

from gaframe.testing import invoke

MAZE = ("--env", "maze", "--evaluator", "serial", "--quiet")


def store(tmp_path):
    return f"sqlite:///{tmp_path / 'mlflow.db'}"


def into(tmp_path):
    """The store and the artifacts in tmp_path (MLflow's own default for the files is ./mlruns)."""
    return ("--set", f"track.mlflow.tracking_uri={store(tmp_path)}",
            "--set", f"track.mlflow.artifact_location={tmp_path / 'artifacts'}")


def state(run_dir):
    return json.loads((run_dir / "tracking.json").read_text())["mlflow"]


def steps(client, run_id, key):
    return [(m.step, m.value) for m in client.get_metric_history(run_id, key)]


def history(run_dir, column):
    lines = (run_dir / "history.csv").read_text().splitlines()
    at = lines[0].split(",").index(column)
    return [(int(line.split(",")[0]), float(line.split(",")[at])) for line in lines[1:]]


def test_a_run_logs_its_config_each_generation_and_its_files(tmp_path, monkeypatch):
    out = tmp_path / "run"
    (tmp_path / "cwd").mkdir()
    monkeypatch.chdir(tmp_path / "cwd")
    res = invoke("run", *MAZE, "--seed", "1", "--track", "mlflow", *into(tmp_path),
                 "--set", "track.mlflow.experiment=mazes", "--out", out)
    assert res.code == 0, res.err
    client = MlflowClient(store(tmp_path))
    run = client.get_run(state(out)["run_id"])
    assert run.info.status == "FINISHED" and run.info.run_name == "run"
    assert client.get_experiment(run.info.experiment_id).name == "mazes"
    params = run.data.params
    assert params["env"] == "maze" and params["population"] == "100" and params["seed"] == "1"
    assert params["perception"] == "gaframe-maze:item-direction" and params["mutation_rate"] == "0.05"
    for key in ("best", "mean", "std", "evaluations", "seconds"):
        logged = steps(client, run.info.run_id, key)
        assert [s for s, _ in logged] == [s for s, _ in history(out, key)]
        assert [v for _, v in logged] == pytest.approx([v for _, v in history(out, key)], abs=1e-6)  # history.csv: 6 decimals
    result = json.loads((out / "result.json").read_text())
    assert run.data.metrics["solved"] == 1.0 and result["solved"]
    assert run.data.metrics["generation_solved"] == result["generation_solved"]
    assert run.data.tags["gaframe.solved_on"] == result["solved_on"]
    artifacts = {a.path for a in client.list_artifacts(run.info.run_id)}
    assert {"elitist.json", "result.json", "history.csv", "config.toml", "trajectory.png"} <= artifacts
    assert "checkpoint.npz" not in artifacts and "tracking.json" not in artifacts
    assert run.info.artifact_uri.startswith((tmp_path / "artifacts").as_uri())
    assert not any((tmp_path / "cwd").iterdir())  # the store and the files where they were asked to go


def test_resume_continues_the_same_mlflow_run_each_step_once(tmp_path):
    out = tmp_path / "run"
    sets = into(tmp_path)
    assert invoke("run", *MAZE, "--seed", "6", "--generations", "3", "--track", "mlflow", *sets, "--out", out).code == 0
    first = state(out)["run_id"]
    assert invoke("resume", out, "--generations", "7", "--quiet").code == 0
    assert state(out)["run_id"] == first
    client = MlflowClient(store(tmp_path))
    assert len(client.search_runs([client.get_run(first).info.experiment_id])) == 1
    assert [s for s, _ in steps(client, first, "best")] == [s for s, _ in history(out, "best")] == list(range(1, 8))
    assert client.get_run(first).info.status == "FINISHED"


def test_a_sweep_is_a_parent_run_with_a_child_per_run(tmp_path):
    out = tmp_path / "sweep"
    res = invoke("sweep", "--env", "maze", "--seeds", "1-2", "--vary", "series_length=1|2", "--generations", "4",
                 "--track", "mlflow", *into(tmp_path), "--jobs", "2",
                 "--out", out)
    assert res.code == 0, res.err
    client = MlflowClient(store(tmp_path))
    parent = client.get_run(state(out)["parent_run_id"])
    assert parent.info.status == "FINISHED" and parent.data.params["vary.series_length"] == "1|2"
    assert parent.data.metrics["runs"] == 4.0
    assert {"summary.csv", "sweep.json"} <= {a.path for a in client.list_artifacts(parent.info.run_id)}
    children = client.search_runs([parent.info.experiment_id],
                                  filter_string=f"tags.mlflow.parentRunId = '{parent.info.run_id}'")
    names = sorted(c.info.run_name for c in children)
    assert names == ["series_length=1/seed-1", "series_length=1/seed-2", "series_length=2/seed-1",
                     "series_length=2/seed-2"]
    assert all(c.info.status == "FINISHED" for c in children)
    assert {(c.data.params["series_length"], c.data.params["seed"]) for c in children} == \
        {("1", "1"), ("1", "2"), ("2", "1"), ("2", "2")}


def test_the_default_store_is_mlflows_own_in_the_working_directory(tmp_path):
    """No tracking_uri, no MLFLOW_TRACKING_URI: MLflow's default for the directory the user is in."""
    env = {k: v for k, v in os.environ.items() if not k.startswith("MLFLOW_")}
    done = subprocess.run([sys.executable, "-m", "gaframe", "run", *MAZE, "--seed", "1", "--generations", "2",
                           "--track", "mlflow", "--out", "r"], cwd=tmp_path, env=env, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    uri = state(tmp_path / "r")["tracking_uri"]
    assert uri == f"sqlite:///{tmp_path / 'mlflow.db'}" and (tmp_path / "mlflow.db").exists()
    run = MlflowClient(uri).get_run(state(tmp_path / "r")["run_id"])
    assert run.info.artifact_uri.startswith((tmp_path / "mlruns").as_uri()) or \
        run.info.artifact_uri.startswith(str(tmp_path / "mlruns"))


@pytest.mark.parametrize("sets, message", [
    (("--set", "track.mlflow.flush_seconds=-1"), "flush_seconds must be a number >= 0"),
    (("--set", "track.mlflow.colour=red"), "colour"),
])
def test_a_bad_option_is_one_line_and_no_run_directory(tmp_path, sets, message):
    res = invoke("run", *MAZE, "--generations", "2", "--track", "mlflow", *sets, "--out", tmp_path / "r")
    assert res.code == 2 and len(res.err.strip().splitlines()) == 1 and message in res.err, res.err
    assert not (tmp_path / "r").exists()


def test_a_store_mlflow_cannot_reach_is_one_line_naming_the_tracker(tmp_path):
    res = invoke("run", *MAZE, "--generations", "2", "--track", "mlflow",
                 "--set", "track.mlflow.tracking_uri=nosuchscheme://x", "--out", tmp_path / "r")
    assert res.code == 2 and len(res.err.strip().splitlines()) == 1, res.err
    assert "tracker 'mlflow' (gaframe-mlflow" in res.err and "nosuchscheme" in res.err
    assert "the run's files in" in res.err and "are complete" in res.err  # the refusal came after the run


def test_a_replay_made_afterwards_joins_the_runs_artifacts(tmp_path):
    out = tmp_path / "run"
    assert invoke("run", *MAZE, "--seed", "1", "--track", "mlflow", *into(tmp_path),
                  "--out", out).code == 0
    res = invoke("replay", out, "--stride", "5")
    assert res.code == 0 and (out / "replay.gif").exists(), res.err
    client = MlflowClient(store(tmp_path))
    assert "replay.gif" in {a.path for a in client.list_artifacts(state(out)["run_id"])}


def test_a_replay_finds_its_run_by_key_where_tracking_json_has_no_run_id(tmp_path):
    """A short run from Python ends before the writer has created its MLflow run (the writer waits for
    the run's next message, its end), so tracking.json may have only the key the run was tagged with."""
    import gaframe
    import gaframe_mlflow

    out = tmp_path / "run"
    gaframe.evolve("maze", seed=1, out=str(out), evaluator="serial",
                   track={"mlflow": {"tracking_uri": store(tmp_path), "artifact_location": str(tmp_path / "artifacts")}})
    gaframe_mlflow.wait()
    kept = state(out)
    kept.pop("run_id", None)  # as when the run ended before the writer told it the id
    (out / "tracking.json").write_text(json.dumps({"mlflow": kept}))
    res = invoke("replay", out, "--stride", "5")
    assert res.code == 0 and (out / "replay.gif").exists(), res.err
    client = MlflowClient(store(tmp_path))
    run = client.search_runs([client.get_experiment_by_name("gaframe").experiment_id],
                             filter_string=f"tags.`gaframe.key` = '{kept['key']}'")[0]
    assert "replay.gif" in {a.path for a in client.list_artifacts(run.info.run_id)}


def test_a_terminated_run_is_killed_in_mlflow_and_resume_finishes_the_same_run(tmp_path):
    """A real process, SIGTERM mid-run: the MLflow run ends KILLED with what was logged; `gaframe resume`
    makes it RUNNING again and FINISHED, each generation's step logged once."""
    import signal
    import time

    out = tmp_path / "run"
    command = [sys.executable, "-m", "gaframe", "run", "--env", "gym", "--set", "id=Acrobot-v1", "--seed", "1",
               "--generations", "50", "--evaluator", "serial", "--quiet", "--track", "mlflow", *into(tmp_path),
               "--set", "track.mlflow.flush_seconds=0", "--out", str(out)]
    proc = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and not (
                (out / "history.csv").exists() and len((out / "history.csv").read_text().splitlines()) >= 3):
            time.sleep(0.2)
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert "terminated:" in err and f"gaframe resume {out}" in err, err
    client = MlflowClient(store(tmp_path))
    run_id = state(out)["run_id"]
    assert client.get_run(run_id).info.status == "KILLED"
    done = len((out / "history.csv").read_text().splitlines()) - 1
    assert invoke("resume", out, "--generations", str(done + 2), "--quiet").code == 0
    assert state(out)["run_id"] == run_id and client.get_run(run_id).info.status == "FINISHED"
    assert [s for s, _ in steps(client, run_id, "best")] == list(range(1, done + 3))


def _killed_mid_run(tmp_path, out, kill):
    """A real `gaframe run --track mlflow` process, stopped by ``kill(proc)`` once two generations are in
    history.csv; returns its stderr."""
    import time

    command = [sys.executable, "-m", "gaframe", "run", "--env", "gym", "--set", "id=Acrobot-v1", "--seed", "1",
               "--generations", "50", "--evaluator", "serial", "--quiet", "--track", "mlflow", *into(tmp_path),
               "--set", "track.mlflow.flush_seconds=0", "--out", str(out)]
    proc = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and not (
                (out / "history.csv").exists() and len((out / "history.csv").read_text().splitlines()) >= 3):
            time.sleep(0.2)
        kill(proc)
        _, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
    return err


def _run_with_key(client, key, status=None, seconds=60):
    """The MLflow run tagged with this gaframe key, once it has ``status`` (the writer may still be at work)."""
    import time

    deadline = time.monotonic() + seconds
    while True:
        runs = client.search_runs([e.experiment_id for e in client.search_experiments()],
                                  filter_string=f"tags.`gaframe.key` = '{key}'")
        if runs and (status is None or runs[0].info.status == status) or time.monotonic() > deadline:
            return runs[0] if runs else None
        time.sleep(0.2)


def test_a_run_killed_outright_is_ended_killed_by_the_writer_and_resume_finds_it_by_its_key(tmp_path):
    """SIGKILL: the run's process says nothing and tracking.json has no run id yet. The writer, a process
    of its own, sees its pipe close, writes what it was sent and ends the MLflow run KILLED; `gaframe
    resume` finds that run again by its key and finishes it, each generation's step once."""
    import signal

    out = tmp_path / "run"
    _killed_mid_run(tmp_path, out, lambda proc: proc.send_signal(signal.SIGKILL))
    kept = state(out)
    assert "run_id" not in kept and kept["key"]
    client = MlflowClient(store(tmp_path))
    killed = _run_with_key(client, kept["key"], "KILLED")
    assert killed is not None and killed.info.status == "KILLED"
    assert steps(client, killed.info.run_id, "best")  # what it was sent before the kill is kept
    done = len((out / "history.csv").read_text().splitlines()) - 1
    assert invoke("resume", out, "--generations", str(done + 2), "--quiet").code == 0
    assert state(out)["run_id"] == killed.info.run_id
    assert client.get_run(killed.info.run_id).info.status == "FINISHED"
    assert [s for s, _ in steps(client, killed.info.run_id, "best")] == list(range(1, done + 3))


def test_ctrl_c_reaches_the_run_not_the_writer_and_the_mlflow_run_ends_killed(tmp_path):
    """Ctrl-C in a terminal signals the whole process group, the writer included: the writer ignores it, so
    the run's process can tell it how the run ended."""
    import signal

    out = tmp_path / "run"
    err = _killed_mid_run(tmp_path, out, lambda proc: os.killpg(proc.pid, signal.SIGINT))
    assert "interrupted:" in err and "Traceback" not in err, err
    run = MlflowClient(store(tmp_path)).get_run(state(out)["run_id"])
    assert run.info.status == "KILLED" and run.data.metrics["best"] > 0


def test_from_python_the_result_comes_first_and_wait_has_the_whole_record(tmp_path):
    """`gaframe.evolve` returns with the run's result; the writer completes the MLflow run, and
    `gaframe_mlflow.wait()` returns once it has."""
    import gaframe
    import gaframe_mlflow

    out = tmp_path / "run"
    result = gaframe.evolve("maze", seed=1, out=str(out), evaluator="serial",
                            track={"mlflow": {"tracking_uri": store(tmp_path),
                                              "artifact_location": str(tmp_path / "artifacts")}})
    gaframe_mlflow.wait()
    kept = state(out)  # the run id only if the writer had told it before the run ended; the key always
    found = MlflowClient(store(tmp_path)).search_runs(
        [MlflowClient(store(tmp_path)).get_experiment_by_name("gaframe").experiment_id],
        filter_string=f"tags.`gaframe.key` = '{kept['key']}'")
    assert len(found) == 1 and kept.get("run_id", found[0].info.run_id) == found[0].info.run_id
    run = found[0]
    assert run.info.status == "FINISHED" and run.data.metrics["best_fitness"] == result.best_fitness
    # created after the run's result, but dated from its start: the run's own seconds, not the store's moment
    assert (run.info.end_time - run.info.start_time) / 1000 >= 0.9 * run.data.metrics["wall_seconds"]
    assert [s for s, _ in steps(MlflowClient(store(tmp_path)), run.info.run_id, "best")] == \
        list(range(1, result.generations + 1))
