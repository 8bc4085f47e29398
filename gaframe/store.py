"""The run directory: resolved config, history, elitist, result and checkpoint.

Every file is written atomically (to a temporary name, then renamed), so a run
cut off at any moment leaves the previous complete version behind. The
checkpoint is an ``.npz`` of plain arrays plus one JSON string: no pickle.
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import os
import tempfile
import time
import warnings
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from gaframe.errors import GaframeError

HISTORY_FIELDS = ("generation", "best", "mean", "std", "evaluations", "seconds")


TMP_SUFFIX = ".gaframe-tmp"


def atomic_write(path: Path, data: bytes) -> None:
    """Write to a temporary file of a unique name beside ``path``, fsync it, rename it, fsync the folder.

    A reader sees the old file or the new one, never half of one, and after a crash the
    new one is on disk once this returns.
    """
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=TMP_SUFFIX, dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise
    folder = os.open(path.parent, os.O_RDONLY)
    try:
        os.fsync(folder)
    finally:
        os.close(folder)


def default_run_path(env: str, root: str | Path = "runs") -> Path:
    stamp = time.strftime("%Y%m%d-%H%M%S")
    base = Path(root) / f"{env}-{stamp}"
    path, i = base, 2
    while path.exists():
        path = base.with_name(f"{base.name}-{i}")
        i += 1
    return path


class RunDirectory:
    """One run's files. ``create`` never reuses a directory that exists."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self._lock: Any = None

    # -- one writer -------------------------------------------------------------------------
    def lock(self) -> None:
        """Become the directory's only writer, or a one-line error naming the writer there is.

        ``fcntl.flock`` on ``.lock``: the kernel releases it when the holding process ends,
        however it ends, so a lock of a dead process is never in the way.
        """
        if self._lock is not None:
            return
        import fcntl
        import socket

        path = self.path / ".lock"
        while True:
            fh = open(path, "a+", encoding="utf-8")
            try:
                fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                fh.seek(0)
                holder = fh.read().strip() or "another process"
                fh.close()
                raise GaframeError(f"{str(self.path)!r} is being written by {holder}; wait for it to finish, "
                                   f"or stop it, then try again") from None
            try:  # the file we locked is still the one at .lock (the last writer removes it when done)
                if os.fstat(fh.fileno()).st_ino == os.stat(path).st_ino:
                    break
            except FileNotFoundError:
                pass
            fh.close()
        for stale in self.path.glob(f".*{TMP_SUFFIX}"):  # left by a writer killed mid-write
            with contextlib.suppress(FileNotFoundError):
                stale.unlink()
        fh.seek(0)
        fh.truncate()
        fh.write(f"pid {os.getpid()} on {socket.gethostname()} since {time.strftime('%Y-%m-%d %H:%M:%S')}\n")
        fh.flush()
        self._lock = fh

    def unlock(self) -> None:
        if self._lock is not None:
            try:
                os.unlink(self.path / ".lock")  # while still held: the next writer makes a fresh one
            except FileNotFoundError:
                pass
            self._lock.close()  # closing the descriptor releases the flock
            self._lock = None

    @classmethod
    def create(cls, path: str | Path) -> RunDirectory:
        path = Path(path)
        if path.exists():
            raise GaframeError(f"run directory {str(path)!r} already exists; choose another --out")
        try:
            path.mkdir(parents=True)
        except OSError as exc:
            raise GaframeError(f"cannot create run directory {str(path)!r}: {exc.strerror}") from None
        return cls(path)

    @classmethod
    def open(cls, path: str | Path) -> RunDirectory:
        path = Path(path)
        if not (path / "config.toml").is_file():
            raise GaframeError(f"{str(path)!r} is not a run directory (no config.toml in it)")
        return cls(path)

    # -- files --------------------------------------------------------------------------------
    @property
    def config_path(self) -> Path:
        return self.path / "config.toml"

    def write_text(self, name: str, text: str) -> None:
        atomic_write(self.path / name, text.encode("utf-8"))

    def write_json(self, name: str, data: Any) -> None:
        self.write_text(name, json.dumps(data, indent=2, default=json_default) + "\n")

    def read_json(self, name: str, keys: tuple[str, ...] = ()) -> Any:
        """A JSON file of the run; ``keys`` it must hold, or one line naming the file and what is missing."""
        path = self.path / name
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except FileNotFoundError:
            raise GaframeError(f"{str(self.path)!r} has no {name}: the run did not finish") from None
        except UnicodeDecodeError as exc:
            raise GaframeError(f"{path}: not UTF-8 text ({exc.reason} at byte {exc.start}); the file is damaged") from None
        except json.JSONDecodeError as exc:
            raise GaframeError(f"{path}: not valid JSON ({exc})") from None
        except OSError as exc:
            raise GaframeError(f"cannot read {path}: {exc.strerror}") from None
        missing = [k for k in keys if not isinstance(data, dict) or k not in data]
        if missing:
            raise GaframeError(f"{path}: missing {', '.join(map(repr, missing))}; the file is damaged or was "
                               f"written by something else")
        return data

    def write_history(self, rows: list[Mapping[str, Any]]) -> None:
        buf = io.StringIO()
        writer = csv.DictWriter(buf, fieldnames=HISTORY_FIELDS, lineterminator="\n")
        writer.writeheader()
        for row in rows:
            writer.writerow({k: _csv_value(row[k]) for k in HISTORY_FIELDS})
        self.write_text("history.csv", buf.getvalue())

    def read_history(self) -> list[dict[str, float]]:
        path = self.path / "history.csv"
        if not path.exists():
            return []
        try:
            with open(path, newline="", encoding="utf-8") as fh:
                reader = csv.DictReader(fh)
                missing = [f for f in HISTORY_FIELDS if f not in (reader.fieldnames or [])]
                if missing:
                    raise GaframeError(f"{path}: no column {', '.join(map(repr, missing))}; the file is damaged")
                return [
                    {k: (int(row[k]) if k in ("generation", "evaluations") else float(row[k])) for k in HISTORY_FIELDS}
                    for row in reader
                ]
        except UnicodeDecodeError as exc:
            raise GaframeError(f"{path}: not UTF-8 text ({exc.reason} at byte {exc.start}); the file is damaged") from None
        except (ValueError, TypeError) as exc:
            raise GaframeError(f"{path}: a row that is not numbers ({exc}); the file is damaged") from None

    # -- checkpoint ---------------------------------------------------------------------------
    def write_checkpoint(self, arrays: Mapping[str, np.ndarray], meta: Mapping[str, Any]) -> None:
        buf = io.BytesIO()
        np.savez(buf, meta=np.array(json.dumps(meta, default=json_default)), **arrays)
        current = self.path / "checkpoint.npz"
        if current.exists():  # the last two are kept: one damaged file loses at most one generation
            os.replace(current, self.path / "checkpoint.prev.npz")
        atomic_write(current, buf.getvalue())

    def read_checkpoint(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """The last checkpoint; if it is damaged, the one before it (with a warning), else one line."""
        try:
            return self._read_checkpoint(self.path / "checkpoint.npz")
        except GaframeError as damaged:
            previous = self.path / "checkpoint.prev.npz"
            if not previous.exists():
                raise
            arrays, meta = self._read_checkpoint(previous)
            warnings.warn(f"{damaged}; using the checkpoint before it (generation "
                          f"{meta['engine'].get('generation', '?')})", stacklevel=2)
            return arrays, meta

    def _read_checkpoint(self, path: Path) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        if not path.exists():
            raise GaframeError(f"{str(self.path)!r} has no {path.name} to resume from")
        try:
            with np.load(path, allow_pickle=False) as data:
                arrays = {k: data[k] for k in data.files if k != "meta"}
                meta = json.loads(str(data["meta"]))
        except Exception as exc:  # noqa: BLE001 - zip, npy or JSON damage: one line, whatever numpy raises
            raise GaframeError(f"{path}: damaged ({type(exc).__name__}: {exc}); it cannot be resumed. Start "
                               f"again with: gaframe run --config {self.config_path} --out NEW") from None
        needed = ("engine", "best_fitness", "best_seed", "generation_solved", "evaluations", "elapsed")
        missing = [k for k in needed if not isinstance(meta, dict) or k not in meta]
        if missing or "best_genome" not in arrays:
            raise GaframeError(f"{path}: damaged (missing {', '.join(missing or ['best_genome'])}); it cannot be "
                               f"resumed")
        return arrays, meta


def _csv_value(value: Any) -> Any:
    return f"{value:.6g}" if isinstance(value, float) else value


def json_default(value: Any) -> Any:
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return float(value)
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"cannot write {type(value).__name__} as JSON")
