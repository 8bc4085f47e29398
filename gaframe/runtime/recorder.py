"""The run directory's writer: checkpoints in the background, history, the final files.

A :class:`Recorder` knows the directory, the configuration and what a checkpoint holds
(:class:`~gaframe.runtime.loop.Snapshot`: plain arrays and values); it knows nothing of the
engine or the loop. The checkpoint is the truth: one atomic ``.npz`` with the engine's arrays,
the generator state, the history and the fitness cache as JSON; ``history.csv`` is derived and
written after it, so an interruption between the two cannot make ``resume`` repeat work.
"""

from __future__ import annotations

import json
import threading
import time
from dataclasses import asdict
from typing import Any, Callable

import numpy as np

from gaframe.contract.checks import raised
from gaframe.contract.observed import RunResult
from gaframe.runtime.config import RunConfig
from gaframe.runtime.directory import RunDirectory, json_default, replacing


class Recorder:
    """Writes one run directory: ``who`` names the engine whose state a checkpoint holds, for errors.

    :meth:`take` keeps the state after a generation and writes it at most every so often, in a
    thread of its own; :meth:`flush` writes what is left (at every stop, error and signal), so a
    resume continues from the last finished generation, or after a kill from at most
    ``CHECKPOINT_SECONDS`` before it. ``checkpointed`` is the generation of the last checkpoint
    written (None: none yet).
    """

    def __init__(self, directory: RunDirectory, config: RunConfig, seed_from: str | None, who: str) -> None:
        self.directory, self.config, self.seed_from, self.who = directory, config, seed_from, who
        self.checkpointed: int | None = None
        self.config_pending = False  # a resume's new generation limit: config.toml takes it at the next checkpoint
        self._unsaved: tuple[Any, list[dict[str, Any]]] | None = None  # taken, not yet written
        self._saved_at = time.monotonic()
        self._writer: BackgroundWrite | None = None
        self._played: tuple[Any, dict[str, Any]] = (None, {})

    @property
    def pending(self) -> bool:
        """A state is taken and not written yet."""
        return self._unsaved is not None

    def take(self, snapshot: Any, history: list[dict[str, Any]], at_most_every: float | None = None) -> None:
        """Keep ``snapshot`` (with the run's ``history``, of which it covers ``snapshot.rows`` rows) as the
        next checkpoint: written now, or with ``at_most_every`` (seconds) only if that long has passed
        since the last write (in the background). The fitness cache goes in too, so a resumed run plays
        (and counts) exactly the episodes the uncut run would have."""
        if self._unsaved is None and self.checkpointed is None:
            self._split_state(snapshot.engine)  # the first generation's: a state the file cannot hold fails at once
        self._unsaved = (snapshot, history)
        if at_most_every is None:
            self.flush()
        elif time.monotonic() - self._saved_at >= at_most_every and not self.writing():
            self.flush(background=True)

    def _split_state(self, state: dict[str, Any]) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """The engine state's arrays, and its other values, which must be JSON."""
        arrays, plain = {}, {}
        for k, v in state.items():
            if isinstance(v, np.ndarray):
                arrays[k] = v
            else:
                plain[k] = v
        try:
            json.dumps(plain, default=json_default)
        except Exception as exc:  # noqa: BLE001
            raise raised("engine", exc, " in state(): it must hold numpy arrays and JSON values only"
                         ).named(self.who) from exc
        return arrays, plain

    def _contents(self, snapshot: Any, history: list[dict[str, Any]]) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """The checkpoint's arrays and metadata from a snapshot."""
        engine_arrays, plain = self._split_state(snapshot.engine)
        arrays = {f"engine.{k}": v for k, v in engine_arrays.items()}
        arrays["best_genome"] = snapshot.best_genome
        arrays["cache_keys"] = snapshot.cache.packed()
        arrays["cache_values"] = snapshot.cache.values
        meta = {
            "engine": plain,
            "best_fitness": snapshot.best_fitness,
            "best_seed": snapshot.best_seed,
            "generation_solved": snapshot.generation_solved,
            "evaluations": snapshot.evaluations,
            "elapsed": snapshot.elapsed,
            "seed_from": self.seed_from,
            "rounds": {"round": snapshot.round, "start": snapshot.round_start, "improved_at": snapshot.improved_at,
                       "starts": list(snapshot.round_starts)},
            "history": history[:snapshot.rows],
            "format": CHECKPOINT_FORMAT,
            "config": self._played_config(),
        }
        if snapshot.confirmations:  # a game that is not deterministic, once a candidate was held to the target
            meta["confirm"] = {"evaluations": snapshot.confirmations, "rejected": [k.hex() for k in snapshot.rejected],
                               "held": list(snapshot.held) if snapshot.held is not None else None}
        return arrays, meta

    def _played_config(self) -> dict[str, Any]:
        """``played_config(self.config)``, worked out once per configuration (it is JSON round-tripped)."""
        if self._played[0] is not self.config:
            self._played = (self.config, played_config(self.config))
        return self._played[1]

    def flush(self, quiet: bool = False, background: bool = False) -> None:
        """Write the state :meth:`take` kept, if it is not written yet, after the write in flight.

        ``background``: in a thread of its own (the once-a-second writes, whose fsyncs would
        otherwise stall the loop; the state it writes is never changed afterwards), its error
        raised by the next flush. ``quiet``: on the way out of an error or a signal, where a
        failed write must not hide what stopped the run.
        """
        try:
            self.join()
        except Exception:  # noqa: BLE001
            if not quiet:
                raise
        if self._unsaved is None:
            return
        snapshot, history = self._unsaved
        try:
            arrays, meta = self._contents(snapshot, history)
        except Exception:  # noqa: BLE001
            if not quiet:
                raise
            return
        self._unsaved = None
        self._saved_at = time.monotonic()
        if background:
            self._writer = BackgroundWrite(self._write_checkpoint, arrays, meta)
            self._writer.start()
            return
        try:
            self._write_checkpoint(arrays, meta)
        except Exception:  # noqa: BLE001
            if quiet:
                return
            raise

    def _write_checkpoint(self, arrays: dict[str, np.ndarray], meta: dict[str, Any]) -> None:
        history = meta["history"]
        # one fsync of the folder for both names (FSYNC-ONCE): each file's data is fsynced on its own
        self.directory.write_checkpoint(arrays, meta, folder=False)
        self.directory.write_history(history, folder=False)
        self.directory.sync()
        self.checkpointed = history[-1]["generation"]
        if self.config_pending:  # a resume's new generation limit, recorded once it has played on
            self.directory.write_text("config.toml", self.config.to_toml())
            self.config_pending = False

    def writing(self) -> bool:
        return self._writer is not None and not self._writer.done()

    def join(self, quiet: bool = False) -> None:
        """Wait for the checkpoint being written in the background; raise its error (not if ``quiet``)."""
        writer = self._writer
        try:
            if writer is not None:
                writer.result()
        except Exception:  # noqa: BLE001
            if not quiet:
                raise
        finally:
            if writer is not None and writer.done():
                self._writer = None

    def write_history(self, history: list[dict[str, Any]]) -> None:
        """``history.csv`` as the checkpoint's history has it (a resume of a run killed during its final
        writes, where it may lag the checkpoint's), after the write in flight."""
        self.join()
        self.directory.write_history(history)

    def write_final(self, draw: Callable[[Any], None], elitist: dict[str, Any], result: RunResult) -> None:
        """The picture (``draw(path)``), ``elitist.json``, then ``result.json``: a run with it has all its files."""
        with replacing(self.directory.path / "trajectory.png", folder=False) as tmp:
            draw(tmp)
        self.directory.write_json("elitist.json", elitist, folder=False)
        self.directory.sync()  # the picture's and the elitist's names at once (FSYNC-ONCE)
        self.join()  # the last checkpoint and history.csv are on disk before result.json
        self.directory.write_json("result.json", asdict(result))


class BackgroundWrite:
    """One checkpoint write in a daemon thread of its own, with a future's ``done`` and ``result``.

    Not a thread pool's: a pool's worker is a non-daemon thread that the interpreter joins at
    exit, and one started at the moment of a Ctrl-C (between its start and the pool's note of it)
    is never told to stop, so the process hung at exit (``gaframe sweep`` interrupted right after
    a checkpoint began: 3 of 30 under load). The run joins its write on every way out; a daemon
    thread cut at exit leaves at most a temporary file, never a half-written checkpoint (the
    write is atomic). A write interrupted before its thread started is done by ``result()``.
    """

    def __init__(self, write: Callable[..., None], *args: Any) -> None:
        self._call = (write, args)
        self._error: BaseException | None = None
        self._here = False  # written by result(), in the caller's thread
        self._thread = threading.Thread(target=self._run, name="gaframe-checkpoint", daemon=True)

    def start(self) -> None:
        self._thread.start()

    def _run(self) -> None:
        write, args = self._call
        try:
            write(*args)
        except BaseException as exc:  # noqa: BLE001 - raised again by result(), in the run's thread
            self._error = exc
        finally:  # written (or failed): the arrays let go of, so an engine may free its population
            del write, args
            self._call = None  # type: ignore[assignment]

    def done(self) -> bool:
        return self._here or (self._thread.ident is not None and not self._thread.is_alive())

    def result(self) -> None:
        if self._here:
            return
        if self._thread.ident is None:  # never started (interrupted before): written here instead
            self._here = True
            write, args = self._call
            write(*args)
            return
        self._thread.join()
        if self._error is not None:
            raise self._error


#: The checkpoint's layout: 2 adds "format" and "config" (the configuration that made it).
CHECKPOINT_FORMAT = 2


#: A running ``gaframe run`` writes its checkpoint at most this often (seconds), and at every stop.
CHECKPOINT_SECONDS = 1.0


#: Settings a resume may change: the generation limit, and the guards against endless episodes
#: (they change no episode that ends; one that does not ends the run with an error).
UNPLAYED = frozenset({"generations", "max_steps", "episode_seconds", "track"})


def played_config(config: RunConfig) -> dict[str, Any]:
    """What a run's history depends on: its resolved configuration, the generation limit aside, flat
    (``options.env.map``), so a refused resume can name exactly what changed."""
    plain = json.loads(json.dumps({k: v for k, v in config.to_dict().items() if k not in UNPLAYED},
                                  default=json_default))
    flat: dict[str, Any] = {}

    def walk(prefix: str, value: Any) -> None:
        if isinstance(value, dict) and value:
            for key, inner in value.items():
                walk(f"{prefix}.{key}" if prefix else key, inner)
        else:
            flat[prefix] = value

    walk("", plain)
    return flat
