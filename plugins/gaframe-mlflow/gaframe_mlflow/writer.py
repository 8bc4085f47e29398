"""The MLflow writer: a process of its own that talks to the MLflow store while the run goes on.

MLflow's client does its work in Python (SQLAlchemy, about 0.1 ms a metric value on a SQLite store,
5 ms a transaction) and holds the GIL while it does, so in the run's process, or a thread of it, every
millisecond of it is a millisecond the GA waits. Here the run's process only hands small tuples to the
writer through a pipe (microseconds), and the writer, started once per process on the first tracked
run, imports MLflow, creates the runs, writes the metrics in batches and the artifacts on the other
core. W&B's client works the same way (its ``wandb-core`` service).

- Ordered: the writer handles what it is sent in the order it was sent. Metrics waiting for the same
  run are written in one batch when the writer is idle or the run's next message comes.
- ``wait()`` (and ``gaframe run``/``resume``/``sweep`` before they exit, through the tracker's ``wait``)
  returns once everything sent so far is in the store; a store's error is raised then, one line.
- At the interpreter's exit the writer is told to finish and waited for; if the run's process is
  killed, the writer sees its pipe close, writes what it has and ends each unfinished run KILLED.
- The writer ignores Ctrl-C: the run's process hears it and says how the run ended (KILLED).
- A process forked from one with a writer (a ``gaframe sweep --jobs`` worker) starts its own.

The messages, parent to writer: ``("open", token, spec)``, ``("metrics", token, rows)``,
``("finish", token, final, tags, files)``, ``("failed", token, status)``, ``("sync", nonce)``,
``("close",)``; writer to parent: ``("opened", token, state)``, ``("error", token, message)``,
``("synced", nonce)``.
"""

from __future__ import annotations

import atexit
import itertools
import os
import subprocess
import sys
import time
from multiprocessing.connection import Connection
from typing import Any

#: One ``log_batch`` call takes at most this many metrics (MLflow takes 1000 values a call, params and tags included).
BATCH = 800
#: And at most this many parameters.
PARAMS = 100
#: How long the interpreter's exit waits for the writer to finish what it was sent.
EXIT_SECONDS = 120.0


class WriterError(RuntimeError):
    """The MLflow store refused something, or the writer process ended: one line."""


class Writer:
    """The run's side: a started writer process and the replies it sent."""

    def __init__(self) -> None:
        to_child, self._child_in = os.pipe()
        self._child_out, from_child = os.pipe()
        self.proc = subprocess.Popen([sys.executable, "-c", "from gaframe_mlflow.writer import main; main()"],
                                     stdin=to_child, stdout=from_child, close_fds=True)
        os.close(to_child)
        os.close(from_child)
        self.send_conn = Connection(self._child_in, readable=False)
        self.recv_conn = Connection(self._child_out, writable=False)
        self.pid = os.getpid()
        self.opened: dict[str, dict[str, Any]] = {}
        self.errors: dict[str, str] = {}
        self.synced: set[int] = set()
        self.said: set[str] = set()  # errors raised in the run's process already
        self.nonces = itertools.count(1)
        self.closed = False
        # a process forked from this one (an evaluator's worker) must not hold the pipe open: the writer
        # learns of a run's process killed outright by the pipe's other end closing
        os.register_at_fork(after_in_child=self._forget)

    def _forget(self) -> None:
        if not self.closed:
            self.closed = True
            for conn in (self.send_conn, self.recv_conn):
                try:
                    conn.close()
                except OSError:
                    pass

    # -- sending and hearing back ------------------------------------------------------------------

    def send(self, message: tuple) -> None:
        try:
            self.send_conn.send(message)
        except OSError:
            raise WriterError(f"the MLflow writer process ended (exit status {self.proc.poll()}); "
                              f"see the lines it printed above") from None

    def _read(self, timeout: float) -> bool:
        """Take in one reply if one comes within ``timeout`` seconds; False if none came."""
        try:
            if not self.recv_conn.poll(timeout):
                return False
            reply = self.recv_conn.recv()
        except (EOFError, OSError):
            raise WriterError(f"the MLflow writer process ended (exit status {self.proc.wait()}); "
                              f"see the lines it printed above") from None
        kind = reply[0]
        if kind == "opened":
            self.opened[reply[1]] = reply[2]
        elif kind == "error":
            self.errors.setdefault(reply[1], reply[2])
        elif kind == "synced":
            self.synced.add(reply[1])
        return True

    def check(self, token: str) -> None:
        """Raise the store's error for this run if the writer has reported one (never waits)."""
        while self._read(0):
            pass
        self._raise([token])

    def _raise(self, tokens: Any) -> None:
        for token in tokens:
            if token in self.errors and token not in self.said:  # each error is raised once
                self.said.add(token)
                raise WriterError(self.errors[token])

    def state(self, token: str, timeout: float | None = None) -> dict[str, Any] | None:
        """This run's id and store once the writer has opened it: waits for that (None after ``timeout``)."""
        deadline = None if timeout is None else time.monotonic() + timeout
        while self._read(0):  # what has come back already
            pass
        while token not in self.opened and token not in self.errors:
            if deadline is not None and time.monotonic() >= deadline:
                return None
            self._read(0.5)
        self.check(token)
        if token not in self.opened:  # its error was raised already
            raise WriterError(self.errors[token])
        return self.opened[token]

    def wait(self, tokens: Any = None) -> None:
        """Until everything sent so far is in the store; the first error of ``tokens`` (all runs if None)."""
        nonce = next(self.nonces)
        self.send(("sync", nonce))
        while nonce not in self.synced:
            self._read(1.0)
        self.synced.discard(nonce)
        self._raise(list(self.errors) if tokens is None else tokens)

    def close(self, timeout: float = EXIT_SECONDS) -> None:
        if self.closed or os.getpid() != self.pid:
            return
        self.closed = True
        deadline = time.monotonic() + timeout
        try:
            self.send_conn.send(("close",))
            while time.monotonic() < deadline and self.proc.poll() is None:
                try:
                    self._read(0.2)
                except WriterError:
                    break
            while self._read(0):
                pass
        except (OSError, WriterError):
            pass
        for token, message in self.errors.items():
            if token not in self.said:  # nobody heard it yet: the last chance to say it
                print(f"gaframe-mlflow: {message}", file=sys.stderr)
        self.errors.clear()
        try:
            self.proc.wait(timeout=max(0.5, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            print(f"gaframe-mlflow: the MLflow writer did not finish within {timeout:g} s; what it had not "
                  f"written is lost", file=sys.stderr)
            self.proc.kill()
        self.send_conn.close()
        self.recv_conn.close()


_writer: Writer | None = None


def writer() -> Writer:
    """This process's writer, started on first use (a forked process starts its own)."""
    global _writer
    if _writer is None or _writer.pid != os.getpid() or _writer.closed:
        _writer = Writer()
        atexit.register(_writer.close)
    return _writer


def wait() -> None:
    """Block until everything this process's MLflow runs sent is in the store (a no-op without a writer).

    ``gaframe run`` waits before it exits; from Python, ``gaframe.evolve(..., track="mlflow")`` returns as
    soon as the run's result is ready, and the MLflow run is complete a moment later: call this before
    reading it back in the same script (the interpreter's exit waits too)."""
    if _writer is not None and _writer.pid == os.getpid() and not _writer.closed:
        _writer.wait()


# -- the store: what the writer and the tracker's own client (a sweep's parent run) both do ---------------


def log_in_batches(client: Any, run_id: str, metrics: list[Any], params: list[Any], tags: list[Any]) -> None:
    """``log_batch`` as often as MLflow's limits a call need (``BATCH`` metrics, ``PARAMS`` params and tags)."""
    while metrics or params or tags:
        client.log_batch(run_id, metrics=metrics[:BATCH], params=params[:PARAMS], tags=tags[:PARAMS])
        metrics, params, tags = metrics[BATCH:], params[PARAMS:], tags[PARAMS:]


def experiment_id(client: Any, experiment: str, artifact_location: str | None) -> str:
    """The experiment's id, made if it is new (its files in ``artifact_location``, a URI); a deleted one is
    refused in one line."""
    found = client.get_experiment_by_name(experiment)
    if found is not None:
        if found.lifecycle_stage != "active":
            raise ValueError(f"MLflow experiment {experiment!r} is deleted; restore it "
                             f"(mlflow experiments restore) or pass another experiment=")
        return found.experiment_id
    return client.create_experiment(experiment, artifact_location=artifact_location)


# -- the writer's side ----------------------------------------------------------------------------------


def find_run(client: Any, experiment: str, key: str) -> str | None:
    """The id of the run tagged ``gaframe.key=key``: a run whose process did not hear its id back (killed,
    or a short run from Python, which does not wait for the store), found by the key it was created with."""
    found = client.get_experiment_by_name(experiment)
    if found is None:
        return None
    runs = client.search_runs([found.experiment_id], filter_string=f"tags.`gaframe.key` = '{key}'", max_results=1)
    return runs[0].info.run_id if runs else None


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0] if text else ''}".rstrip(": ")


class _Run:
    """One gaframe run's MLflow run, as the writer keeps it."""

    def __init__(self, client: Any, run_id: str, logged: int) -> None:
        self.client, self.run_id, self.logged = client, run_id, logged
        self.pending: list[Any] = []  # metrics not yet written
        self.params: list[Any] = []   # sent with the first batch (each call is a transaction)
        self.done = False


class Service:
    """The writer process: reads messages in order, writes each to the store."""

    def __init__(self, incoming: Connection, outgoing: Connection) -> None:
        self.incoming, self.outgoing = incoming, outgoing
        self.runs: dict[str, _Run] = {}
        self.failed: set[str] = set()
        self.clients: dict[str, Any] = {}

    def _client(self, uri: str) -> Any:
        from mlflow.tracking import MlflowClient

        if uri not in self.clients:
            self.clients[uri] = MlflowClient(tracking_uri=uri)
        return self.clients[uri]

    def serve(self) -> None:
        """Handle each message in order, an open not before the run's next message: its first metrics
        (``flush_seconds`` into the run) or its end. A run shorter than that has all of the writer's work
        for it, its creation included, after its result rather than beside it, on a machine whose second
        core is not always there."""
        held: list[tuple] = []
        while True:
            try:
                message = self.incoming.recv()
            except (EOFError, OSError):  # the run's process is gone
                message = ("close",)
            if message[0] == "open":
                held.append(message)
                continue
            for waiting in held:
                self.handle(waiting)
            held = []
            if message[0] == "close":
                break
            self.handle(message)
            if not self.incoming.poll(0):  # idle: write what waits
                self.flush_all()
        self.flush_all()
        for token, run in self.runs.items():
            if not run.done:  # the run's process ended without saying how the run ended
                self._guard(token, lambda run=run: run.client.set_terminated(run.run_id, status="KILLED"))

    def _reply(self, message: tuple) -> None:
        try:
            self.outgoing.send(message)
        except OSError:
            pass  # the run's process is gone: nobody to tell

    def _guard(self, token: str, action: Any) -> None:
        if token in self.failed:
            return
        try:
            action()
        except Exception as exc:  # noqa: BLE001 - the store's error, told to the run's process in one line
            self.failed.add(token)
            self._reply(("error", token, _first_line(exc)))

    def handle(self, message: tuple) -> None:
        kind = message[0]
        if kind == "sync":
            self.flush_all()
            self._reply(("synced", message[1]))
            return
        token = message[1]
        if kind == "open":
            self._guard(token, lambda: self.open(token, message[2]))
            return
        run = self.runs.get(token)
        if run is None:
            return  # its open failed: said already
        if kind == "metrics":
            from mlflow.entities import Metric

            run.pending.extend(Metric(key, value, stamp, step) for key, value, stamp, step in message[2]
                               if step > run.logged)
        elif kind == "finish":
            self._guard(token, lambda: self.finish(run, *message[2:]))
        elif kind == "failed":
            status = "KILLED" if message[2] == "interrupted" else "FAILED"
            self._guard(token, lambda: (self.flush(run), run.client.set_terminated(run.run_id, status=status)))
            run.done = True

    def flush_all(self) -> None:
        for token, run in self.runs.items():
            if run.pending or run.params:
                self._guard(token, lambda run=run: self.flush(run))

    def flush(self, run: _Run, tags: list[Any] | None = None) -> None:
        metrics, params = run.pending, run.params
        run.pending, run.params = [], []
        log_in_batches(run.client, run.run_id, metrics, params, list(tags or []))

    def open(self, token: str, spec: dict[str, Any]) -> None:
        import mlflow
        from mlflow.entities import Param

        os.chdir(spec["cwd"])  # MLflow's default store is the working directory's: the run's, when it started
        uri = spec.get("tracking_uri")
        if uri is None:
            from gaframe_mlflow.tracker import absolute_uri

            uri = absolute_uri(str(mlflow.get_tracking_uri()))
        client = self._client(uri)
        experiment = spec["experiment"]
        if spec.get("run_id") or spec.get("resumed"):
            run_id = spec.get("run_id") or find_run(client, experiment, spec["key"])
        else:
            run_id = None
        if run_id:
            client.get_run(run_id)  # a run deleted from the store: MLflow says so, in one line
            client.update_run(run_id, status="RUNNING")
            # the generations after the checkpoint are played again, the same: each step is logged once
            logged = max((m.step for m in client.get_metric_history(run_id, "best")), default=0)
            run = _Run(client, run_id, logged)
        else:
            tags = dict(spec["tags"])
            parent = spec.get("parent_run_id")
            name = spec.get("run_name") or self._name(client, spec.get("path"), parent)
            created = client.create_run(experiment_id(client, experiment, spec.get("artifact_location")),
                                        run_name=name, tags=tags, start_time=spec.get("start_time"))
            run = _Run(client, created.info.run_id, 0)
            run.params = [Param(key, value) for key, value in spec["params"]]
        self.runs[token] = run
        self._reply(("opened", token, {"run_id": run.run_id, "tracking_uri": uri}))


    @staticmethod
    def _name(client: Any, path: str | None, parent: str | None) -> str | None:
        """The run directory's name; a sweep's child, its path in the sweep (``series_length=2/seed-3``)."""
        from pathlib import Path

        if path is None:
            return None
        if parent:
            sweep = client.get_run(str(parent)).data.tags.get("gaframe.directory")
            if sweep and Path(path).resolve().is_relative_to(sweep):
                return Path(path).resolve().relative_to(sweep).as_posix()
        return Path(path).name

    def finish(self, run: _Run, final: list[tuple], tags: list[tuple[str, str]], files: list[str]) -> None:
        from mlflow.entities import Metric, RunTag

        run.pending.extend(Metric(key, value, stamp, step) for key, value, stamp, step in final)
        self.flush(run, tags=[RunTag(key, value) for key, value in tags])
        for path in files:
            run.client.log_artifact(run.run_id, path)
        run.client.set_terminated(run.run_id, status="FINISHED")
        run.done = True


def main() -> None:
    import logging
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the run's to handle; it then tells the writer
    replies = Connection(os.dup(1), readable=False)
    os.dup2(2, 1)  # anything printed goes to stderr, not into the replies
    import mlflow  # noqa: F401 - what the writer is for, while the run's first generations play

    for name in ("mlflow", "alembic"):  # "Creating initial MLflow database tables" and the like
        logging.getLogger(name).setLevel(logging.WARNING)
    Service(Connection(0, writable=False), replies).serve()


