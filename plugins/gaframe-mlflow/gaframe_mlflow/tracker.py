"""The MLflow tracker: a gaframe run as an MLflow run.

- parameters: the resolved configuration, flat (``options.env.course``), logged once at the start;
- metrics, one step a generation: ``best``, ``mean``, ``std``, ``evaluations``, ``seconds``, ``round``,
  buffered and handed every ``flush_seconds`` and at the end to the writer, a process of its own that
  talks to the store (``writer.py``), so the generation loop never waits on MLflow;
- at the end: ``best_fitness``, ``solved``, ``generation_solved``, the held-out ``validation_fitness`` and
  ``test_fitness`` where the run has them, and the run directory's files as artifacts (``elitist.json``,
  ``result.json``, ``history.csv``, the pictures, the replay GIF);
- ``gaframe resume`` continues the same MLflow run (its id is in the run directory's ``tracking.json``),
  each generation's step logged once;
- ``gaframe sweep --track mlflow``: one parent run for the sweep, each seed or grid point a child run.

Where runs go: ``tracking_uri`` if given (``http://host:5000`` for a server, ``sqlite:///mlflow.db``,
``file:./mlruns``), else MLflow's own choice: ``MLFLOW_TRACKING_URI`` if set, else its default for the
working directory (MLflow 3: ``sqlite:///mlflow.db``, artifacts under ``./mlruns``). A relative local URI
is made absolute once, so a resumed run, or a sweep's worker, reaches the same store.
"""

from __future__ import annotations

import math
import os
import time
import uuid
from pathlib import Path
from typing import Any, Mapping

from gaframe_mlflow.writer import experiment_id, find_run, log_in_batches

#: MLflow keeps at most this many characters of a parameter's value.
PARAM_CHARS = 6000
SCALARS = ("best", "mean", "std", "evaluations", "seconds", "round")


def absolute_uri(uri: str) -> str:
    """``sqlite:///mlflow.db`` -> ``sqlite:////work/x/mlflow.db``, ``./mlruns`` -> ``file:///work/x/mlruns``;
    a server's URI as it is."""
    if uri.startswith("sqlite:///") and not uri.startswith("sqlite:////"):
        return "sqlite:///" + str(Path(uri[len("sqlite:///"):]).resolve())
    if uri.startswith("file:") and not uri.startswith("file:///"):
        return Path(uri[len("file:"):]).resolve().as_uri()
    if "://" not in uri and not uri.startswith(("databricks", "uc")):
        return Path(uri).resolve().as_uri()
    return uri


class MlflowTracker:
    """``--track mlflow``; options (``--set track.mlflow.KEY=VALUE`` or ``[track.mlflow]``):

    - ``tracking_uri``: where runs go (default: MLflow's own choice, see the module);
    - ``experiment``: the experiment's name, made if it is new (default ``gaframe``);
    - ``artifact_location``: where a new experiment keeps its runs' files (default: the store's own
      choice; for a local SQLite store MLflow's is ``./mlruns`` in the working directory);
    - ``run_name``: the MLflow run's name (default: the run directory's name);
    - ``flush_seconds``: how long metrics wait in the buffer at most (default 5; 0 sends each generation);
    - ``parent_run_id``: the MLflow run this one is a child of (``gaframe sweep`` sets it).
    """

    def __init__(self, tracking_uri: str | None = None, experiment: str = "gaframe", run_name: str | None = None,
                 flush_seconds: float = 5.0, parent_run_id: str | None = None,
                 artifact_location: str | None = None) -> None:
        if not isinstance(experiment, str) or not experiment:
            raise ValueError(f"experiment must be a name, not {experiment!r}")
        if not isinstance(flush_seconds, (int, float)) or flush_seconds < 0:
            raise ValueError(f"flush_seconds must be a number >= 0, not {flush_seconds!r}")
        self.uri = tracking_uri
        self.experiment = experiment
        self.run_name = run_name
        self.flush_seconds = float(flush_seconds)
        self.parent_run_id = parent_run_id
        self.artifact_location = artifact_location
        self.client: Any = None
        self.run_id: str | None = None
        self.buffer: list[Any] = []
        self.sent = 0.0
        self.params: list[Any] = []
        self.writer: Any = None
        self.token = self.key = ""

    # -- the store ------------------------------------------------------------------------------------

    def _connect(self, uri: str | None, cwd: str | None = None) -> None:
        """A client of ``uri``; of MLflow's default store for the working directory ``cwd`` (this process's
        if None) where there is no ``uri``."""
        import contextlib

        import mlflow
        from mlflow.tracking import MlflowClient

        if uri is None:
            with contextlib.chdir(cwd or os.getcwd()):
                uri = absolute_uri(str(self.uri or mlflow.get_tracking_uri()))
        self.uri = absolute_uri(str(uri))
        self.client = MlflowClient(tracking_uri=self.uri)

    def _artifact_uri(self) -> str | None:
        """``artifact_location`` as a URI (a local folder made absolute), for a new experiment."""
        where = self.artifact_location
        return Path(where).resolve().as_uri() if where and "://" not in where else where

    def _params(self, params: Mapping[str, Any]) -> None:
        """Sent with the first batch of metrics: each call is a database transaction (5 ms on SQLite)."""
        from mlflow.entities import Param

        self.params = [Param(key, str(value)[:PARAM_CHARS]) for key, value in params.items()]

    def _flush(self) -> None:
        """A sweep's parent run: what waits, with the parameters, in as few calls as MLflow takes."""
        log_in_batches(self.client, self.run_id, self.buffer, self.params, [])
        self.buffer, self.params = [], []
        self.sent = time.monotonic()

    # -- the hook: a run, through the writer process ----------------------------------------------------

    def start(self, run: Any, resumed: Mapping[str, Any] | None) -> dict[str, Any]:
        """Hands the run to this process's writer (started on the first tracked run) and returns at once:
        the writer imports MLflow and creates the run while the first generations play. The state kept
        in ``tracking.json`` gets the run id when the run finishes (or is interrupted); a run killed
        before that is found again on resume by the ``gaframe.key`` tag it was created with."""
        from gaframe_mlflow.writer import writer

        resumed = dict(resumed or {})
        self.token = uuid.uuid4().hex
        self.key = str(resumed.get("key") or self.token)
        uri = resumed.get("tracking_uri") or self.uri
        self.uri = absolute_uri(str(uri)) if uri else None
        if resumed:
            self.experiment = str(resumed.get("experiment") or self.experiment)
        tags = {"mlflow.source.name": "gaframe", "mlflow.user": os.environ.get("USER", "gaframe"),
                "gaframe.env": str(run.config.env), "gaframe.key": self.key}
        if run.path is not None:
            tags["gaframe.directory"] = str(Path(run.path).resolve())
        if self.parent_run_id:
            tags["mlflow.parentRunId"] = str(self.parent_run_id)
        cwd = str(resumed.get("cwd") or os.getcwd())  # MLflow's default store is the working directory's
        spec = {"cwd": cwd, "tracking_uri": self.uri, "experiment": self.experiment,
                "artifact_location": self._artifact_uri(), "run_name": self.run_name, "parent_run_id": self.parent_run_id,
                "path": None if run.path is None else str(run.path), "tags": tags, "key": self.key,
                "params": [(key, str(value)[:PARAM_CHARS]) for key, value in run.params.items()],
                "run_id": resumed.get("run_id"), "resumed": bool(resumed),
                "start_time": int(time.time() * 1000)}  # the run's start: the writer may create it later
        self.writer = writer()
        self.writer.send(("open", self.token, spec))
        self.sent = time.monotonic()
        state = {"key": self.key, "experiment": self.experiment}
        if resumed.get("run_id"):
            state["run_id"] = str(resumed["run_id"])
        if self.uri:
            state["tracking_uri"] = self.uri
        else:  # until the writer says which store that was: a resume or a replay finds it from here
            state["cwd"] = cwd
        return state

    def _send(self) -> None:
        if self.buffer:
            self.writer.send(("metrics", self.token, self.buffer))
            self.buffer = []
        self.sent = time.monotonic()

    def log(self, stats: Any, fitness: Any) -> None:
        stamp = int(time.time() * 1000)
        step = int(stats.generation)
        self.buffer.extend((key, float(getattr(stats, key)), stamp, step) for key in SCALARS)
        if time.monotonic() - self.sent >= self.flush_seconds:
            self.writer.check(self.token)  # the store refused something: the run stops, saying what
            self._send()

    def finish(self, run: Any, result: Any, files: list[Path]) -> dict[str, Any]:
        """Sends the end of the run to the writer; returns the state with the run id, which the kernel adds
        to ``tracking.json``. Only a sweep's run waits for the store here (its worker process may end
        without running the interpreter's exit)."""
        stamp = int(time.time() * 1000)
        step = int(result.generations)
        final = {"best_fitness": result.best_fitness, "solved": float(result.solved),
                 "generation_solved": result.generation_solved, "validation_fitness": result.validation_fitness,
                 "test_fitness": result.test_fitness, "wall_seconds": result.wall_seconds,
                 "total_evaluations": result.evaluations}
        self.writer.check(self.token)
        self._send()
        self.writer.send(("finish", self.token,
                          [(key, float(value), stamp, step) for key, value in final.items()
                           if value is not None and not (isinstance(value, float) and math.isnan(value))],
                          [("gaframe.solved_on", str(result.solved_on)),
                           ("gaframe.evaluation_path", str(result.evaluation_path))],
                          [str(path) for path in files]))
        if self.parent_run_id:
            self.writer.wait([self.token])
            return self._state()
        return self._state(timeout=0)  # the run id if the writer has told it already; else wait() returns it

    def _state(self, timeout: float | None = None) -> dict[str, Any]:
        opened = self.writer.state(self.token, timeout)
        if opened is None:
            return {}
        self.run_id, self.uri = opened["run_id"], opened["tracking_uri"]
        return {"run_id": self.run_id, "tracking_uri": self.uri, "experiment": self.experiment, "key": self.key}

    def failed(self, run: Any, status: str) -> dict[str, Any]:
        """What was logged stays; the MLflow run ends KILLED (Ctrl-C) or FAILED, and ``gaframe resume``
        makes it RUNNING again."""
        if self.writer is None:
            return {}
        self._send()
        self.writer.send(("failed", self.token, status))
        return self._state(timeout=30.0)

    def wait(self) -> dict[str, Any]:
        """Until the store has everything this run sent; its error, if it refused something. Returns the
        state with the run id, which the kernel adds to ``tracking.json``."""
        if self.writer is None:
            return {}
        self.writer.wait([self.token])
        return self._state(timeout=0)

    def attach(self, state: Mapping[str, Any], files: list[Path]) -> None:
        """Files made for the run after it ended (``gaframe replay``'s GIF) join its artifacts."""
        self._connect(state.get("tracking_uri"), state.get("cwd"))
        run_id = state.get("run_id") or find_run(self.client, str(state.get("experiment") or self.experiment),
                                                 str(state.get("key")))
        if run_id is None:
            raise ValueError(f"no MLflow run tagged gaframe.key={state.get('key')} in {self.uri}")
        for path in files:
            self.client.log_artifact(str(run_id), str(path))

    # -- a sweep: the parent run ------------------------------------------------------------------------

    def sweep_started(self, sweep: Mapping[str, Any]) -> dict[str, Any]:
        resumed = sweep.get("resumed")
        if resumed and resumed.get("parent_run_id"):
            self._connect(resumed.get("tracking_uri"))
            self.run_id = str(resumed["parent_run_id"])
            self.client.get_run(self.run_id)
            self.client.update_run(self.run_id, status="RUNNING")
        else:
            from mlflow.utils.mlflow_tags import MLFLOW_SOURCE_NAME

            self._connect(None)
            directory = Path(str(sweep["directory"]))
            created = self.client.create_run(experiment_id(self.client, self.experiment, self._artifact_uri()),
                                             run_name=self.run_name or directory.name,
                                             tags={MLFLOW_SOURCE_NAME: "gaframe sweep",
                                                   "gaframe.directory": str(directory.resolve()),
                                                   "gaframe.runs": str(sweep["runs"])})
            self.run_id = created.info.run_id
            params = {key: value for key, value in dict(sweep["params"]).items() if not key.startswith("seed")}
            params.update({f"vary.{key}": "|".join(map(str, values)) for key, values in dict(sweep["vary"]).items()})
            self._params(params)
        given = {"parent_run_id": self.run_id, "tracking_uri": self.uri, "experiment": self.experiment}
        if self.artifact_location:
            given["artifact_location"] = self.artifact_location
        return given

    def sweep_finished(self, summary: list[dict[str, Any]], files: list[Path]) -> None:
        from mlflow.entities import Metric

        stamp = int(time.time() * 1000)
        runs = sum(int(row.get("runs", 0) or 0) for row in summary)
        solved = sum(int(row.get("solved", 0) or 0) for row in summary)
        self.buffer.extend([Metric("runs", float(runs), stamp, 0), Metric("solved", float(solved), stamp, 0)])
        self._flush()
        for path in files:
            self.client.log_artifact(self.run_id, str(path))
        self.client.set_terminated(self.run_id, status="FINISHED")
