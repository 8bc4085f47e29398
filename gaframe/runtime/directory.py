"""The run directory: resolved config, history, elitist, result and checkpoint.

Every file is written atomically (to a temporary name, then renamed), so a run
cut off at any moment leaves the previous complete version behind. The
checkpoint is an ``.npz`` of plain arrays plus one JSON string: no pickle.
"""

from __future__ import annotations

import contextlib
import csv
import errno
import io
import json
import os
import re
import shutil
import tempfile
import time
import warnings
from pathlib import Path
from typing import Any, BinaryIO, Callable, Mapping

import numpy as np

from gaframe.contract.errors import GaframeError

HISTORY_FIELDS = ("generation", "best", "mean", "std", "evaluations", "seconds")
#: Columns newer than HISTORY_FIELDS, with the value a row (or a file) from before them reads as;
#: written before ``seconds``, which stays the last column (the one that differs between equal runs).
HISTORY_EXTRA = {"round": 1}
#: An engine's own curves (``curves()``: the novelty engine's mean novelty, MAP-Elites's coverage) are columns
#: ``engine.NAME``, after ``round``; a run whose engine draws none has none.
CURVE_PREFIX = "engine."


TMP_SUFFIX = ".gaframe-tmp"
_UMASK = os.umask(0)
os.umask(_UMASK)
#: What a file gaframe writes may be read by: as ``open()`` would make it (mkstemp's are 0600).
FILE_MODE = 0o666 & ~_UMASK


def _temporary(path: Path, suffix: str) -> str:
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name[:40]}.", suffix=suffix, dir=path.parent)
    os.fchmod(fd, FILE_MODE)
    os.close(fd)
    return tmp


def atomic_write(path: Path, data: bytes | memoryview | Callable[[BinaryIO], None], *, folder: bool = True,
                 previous: Path | None = None) -> None:
    """Write to a temporary file of a unique name beside ``path``, fsync it, rename it, fsync the folder.

    A reader sees the old file or the new one, never half of one, and after a crash the
    new one is on disk once this returns. ``folder=False`` leaves the folder's fsync to the
    caller, who writes several files and then fsyncs their folder once
    (:meth:`RunDirectory.sync`): until then a crash may lose the new name, never the data.
    ``data``: the bytes, or a function that writes them to the open file (no copy of them in
    memory). ``previous``: the file ``path`` was is renamed to it, once the new one is written.
    """
    tmp = _temporary(path, TMP_SUFFIX)
    try:
        with open(tmp, "wb") as fh:
            if callable(data):
                data(fh)
            else:
                fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        if previous is not None and path.exists():
            os.replace(path, previous)
        os.replace(tmp, path)
    except BaseException as exc:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        if isinstance(exc, OSError) and exc.filename != str(path):  # say which file: a full disk names none
            raise OSError(exc.errno, exc.strerror, str(path)) from None
        raise
    if folder:
        _fsync_folder(path.parent)


def _fsync_folder(path: Path) -> None:
    folder = os.open(path, os.O_RDONLY)
    try:
        os.fsync(folder)
    finally:
        os.close(folder)


def _reason(exc: OSError, path: Path) -> str:
    """What an OSError means for a path a user gave, in words."""
    if exc.errno == errno.ENAMETOOLONG:
        try:
            limit = os.pathconf(_existing(path), "PC_NAME_MAX")
        except OSError:
            limit = 255
        return f"{exc.strerror} (at most {limit} bytes a name, {os.pathconf('/', 'PC_PATH_MAX')} a path)"
    culprit = Path(str(exc.filename)) if exc.filename else None
    if culprit is not None and culprit != path and exc.errno in (errno.ENOTDIR, errno.EEXIST, errno.ELOOP):
        if culprit.is_symlink() and not _leads_somewhere(culprit):
            return f"{shown(culprit)} is a symbolic link that leads nowhere or in a loop"
        return f"{shown(culprit)} is a file, not a folder"
    if exc.errno == errno.ELOOP:
        return f"{exc.strerror} (a symbolic link in a loop)"
    return exc.strerror or str(exc)


def exists(path: Path) -> bool:
    """Whether the name ``path`` is taken (by anything, a dangling symbolic link too); False for a
    name the system cannot even look up (too long, a loop)."""
    try:
        os.lstat(path)
        return True
    except OSError:
        return False


def _leads_somewhere(path: Path) -> bool:
    try:
        os.stat(path)
        return True
    except OSError:
        return False


def shown(path: Path | str, limit: int = 80) -> str:
    """A path for a message: quoted, and shortened in the middle when it is very long."""
    text = str(path)
    if len(text) > limit:
        text = f"{text[:40]}...{text[-30:]}' ({len(os.fsencode(text))} bytes)"
        return "'" + text
    return repr(text)


def _existing(path: Path) -> Path:
    for parent in (path, *path.parents):
        try:
            if parent.is_dir():
                return parent
        except OSError:
            continue
    return Path(".")


def file_error(exc: OSError, what: str = "write") -> GaframeError:
    """An OSError on a file gaframe reads or writes, as one line naming the file."""
    name = shown(exc.filename) if exc.filename else "a file"
    return GaframeError(f"cannot {what} {name}: {_reason(exc, Path(str(exc.filename or '')))}")


def new_file(path: str | Path, suffixes: tuple[str, ...], option: str) -> Path:
    """The path of a file a command is about to write, or one line on why it cannot be written there.

    It must end in one of ``suffixes`` (a library told "fig" writes "fig.png" and would replace
    that file silently), must not exist, and its folder must exist and be writable.
    """
    path = Path(path)
    if path.suffix.lower() not in suffixes:
        raise GaframeError(f"{option} {shown(path)} must end in {' or '.join(suffixes)}")
    if len(os.fsencode(path.name)) > 255 - len(f".{TMP_SUFFIX}xxxxxxxx"):
        raise GaframeError(f"{option} {shown(path)}: the name is {len(os.fsencode(path.name))} bytes long; "
                           f"at most 230 are allowed")
    if exists(path):
        raise GaframeError(f"{shown(path)} already exists; choose another {option} (gaframe never replaces a file)")
    folder = path.parent
    if not folder.is_dir():
        what = "is not a folder" if exists(folder) else "does not exist"
        raise GaframeError(f"{option} {shown(path)}: {shown(folder)} {what}")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise GaframeError(f"{option} {shown(path)}: {shown(folder)} is not writable")
    return path


@contextlib.contextmanager
def _written_beside(path: Path, publish: Any, folder: bool = True) -> Any:
    """Yield a temporary path beside ``path`` (same suffix) for a library to write; then fsync it and
    ``publish(tmp)`` it under its name, and fsync the folder (not with ``folder=False``: the
    caller does, once for several files). An OSError names ``path``, not the temporary; the
    temporary never outlives the block."""
    tmp = _temporary(path, f"{TMP_SUFFIX}{path.suffix}")
    try:
        try:
            yield Path(tmp)
        except OSError as exc:  # a library writing the file names the temporary, or nothing
            raise OSError(exc.errno, exc.strerror, str(path)) from None
        with open(tmp, "rb") as fh:
            os.fsync(fh.fileno())
        if publish(tmp) and folder:
            _fsync_folder(path.parent)
    finally:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)


def writing_new(path: Path, option: str) -> Any:
    """Yield a temporary path beside ``path`` (same suffix) to write; then give it the name ``path``,
    which must still be free (a link, not a rename, so a file made meanwhile is never replaced)."""
    def link(tmp: str) -> bool:
        try:
            os.link(tmp, path)
        except FileExistsError:
            raise GaframeError(f"{shown(path)} appeared while it was being written; choose another "
                               f"{option}") from None
        return True

    return _written_beside(path, link)


def replacing(path: Path, folder: bool = True) -> Any:
    """Yield a temporary path beside ``path`` (same suffix) for a library to write, then rename it to
    ``path`` if anything was written: a kill mid-write leaves the old file, or none, never half of one.
    ``folder=False``: the caller fsyncs the folder (see :func:`atomic_write`)."""
    def replace(tmp: str) -> bool:
        if not os.path.getsize(tmp):
            return False
        os.replace(tmp, path)
        return True

    return _written_beside(path, replace, folder)


def load_json(path: Path, absent: str, damaged: Any) -> Any:
    """The JSON in ``path``: ``absent`` is the line for a missing file, ``damaged(what)`` the error for
    one that is not UTF-8 JSON; any other trouble reading it is one line naming it."""
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise GaframeError(absent) from None
    except IsADirectoryError:
        raise GaframeError(f"{path}: is a folder, not a file") from None
    except UnicodeDecodeError as exc:
        raise damaged(f"not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    except json.JSONDecodeError as exc:
        raise damaged(f"not valid JSON ({exc})") from None
    except OSError as exc:
        raise file_error(exc, "read") from None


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
        for stale in self.path.glob(f".*{TMP_SUFFIX}*"):  # left by a writer killed mid-write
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

    @staticmethod
    def check_new(path: str | Path) -> None:
        """One line now, before anything is built, for a run directory that cannot be made at ``path``."""
        path = Path(path)
        if exists(path):
            raise GaframeError(f"run directory {shown(path)} already exists; choose another --out")
        for part in path.parts:
            if len(os.fsencode(part)) > 255 - len(".gaframe-new-xxxxxxxx"):
                raise GaframeError(f"cannot create run directory {shown(path)}: a name in it is "
                                   f"{len(os.fsencode(part))} bytes long; at most 230 are allowed")
        ancestor = _existing(path.parent)
        if not os.access(ancestor, os.W_OK | os.X_OK):
            raise GaframeError(f"cannot create run directory {shown(path)}: {ancestor} is not writable")

    @classmethod
    def create(cls, path: str | Path, config: str | None = None) -> RunDirectory:
        """A new run directory at ``path`` (its parents made as needed), holding ``config.toml``.

        With ``config``, the directory is built beside ``path`` under a temporary name and
        renamed into place, so ``path`` never exists without its ``config.toml``: a kill at any
        moment leaves no directory, or one that ``gaframe resume`` starts afresh.
        """
        path = Path(path)
        if exists(path):
            raise GaframeError(f"run directory {shown(path)} already exists; choose another --out")
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            if config is None:
                path.mkdir()
                return cls(path)
            tmp = Path(tempfile.mkdtemp(prefix=".gaframe-new-", dir=path.parent))
        except OSError as exc:
            raise GaframeError(f"cannot create run directory {shown(path)}: {_reason(exc, path)}") from None
        try:
            atomic_write(tmp / "config.toml", config.encode("utf-8"))
            os.rename(tmp, path)
            _fsync_folder(path.parent)
        except OSError as exc:
            shutil.rmtree(tmp, ignore_errors=True)
            if exists(path):
                raise GaframeError(f"run directory {shown(path)} already exists; choose another --out") from None
            raise GaframeError(f"cannot create run directory {shown(path)}: {_reason(exc, path)}") from None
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

    def write_text(self, name: str, text: str, *, folder: bool = True) -> None:
        """Write one file of the run atomically; ``folder=False``: :meth:`sync` follows (see :func:`atomic_write`)."""
        atomic_write(self.path / name, text.encode("utf-8"), folder=folder)

    def write_json(self, name: str, data: Any, *, folder: bool = True) -> None:
        self.write_text(name, json.dumps(data, indent=2, default=json_default) + "\n", folder=folder)

    def sync(self) -> None:
        """fsync the run directory: the names of the files written with ``folder=False`` are on disk."""
        _fsync_folder(self.path)

    def read_json(self, name: str, keys: tuple[str, ...] = ()) -> Any:
        """A JSON file of the run; ``keys`` it must hold, or one line naming the file and what is missing."""
        path = self.path / name
        data = load_json(path, f"{str(self.path)!r} has no {name}: the run did not finish",
                         lambda what: GaframeError(f"{path}: {what}; the file is damaged"))
        missing = [k for k in keys if not isinstance(data, dict) or k not in data]
        if missing:
            raise GaframeError(f"{path}: missing {', '.join(map(repr, missing))}; the file is damaged or was "
                               f"written by something else")
        return data

    def write_history(self, rows: list[Mapping[str, Any]], *, folder: bool = True) -> None:
        buf = io.StringIO()
        curves = list(dict.fromkeys(k for row in rows for k in row if k.startswith(CURVE_PREFIX)))
        writer = csv.DictWriter(buf, fieldnames=(*HISTORY_FIELDS[:-1], *HISTORY_EXTRA, *curves, HISTORY_FIELDS[-1]),
                                lineterminator="\n")
        writer.writeheader()
        for row in rows:
            writer.writerow({**{k: _csv_value(row[k]) for k in HISTORY_FIELDS},
                             **{k: _csv_value(row.get(k, v)) for k, v in HISTORY_EXTRA.items()},
                             **{k: _csv_value(row[k]) if k in row else "" for k in curves}})
        self.write_text("history.csv", buf.getvalue(), folder=folder)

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
                curves = [k for k in reader.fieldnames or [] if k.startswith(CURVE_PREFIX)]
                return [
                    {**{k: (int(row[k]) if k in ("generation", "evaluations") else float(row[k]))
                        for k in HISTORY_FIELDS},
                     **{k: int(row.get(k) or v) for k, v in HISTORY_EXTRA.items()},
                     **{k: float(row[k]) for k in curves if row.get(k)}}
                    for row in reader
                ]
        except UnicodeDecodeError as exc:
            raise GaframeError(f"{path}: not UTF-8 text ({exc.reason} at byte {exc.start}); the file is damaged") from None
        except (ValueError, TypeError) as exc:
            raise GaframeError(f"{path}: a row that is not numbers ({exc}); the file is damaged") from None

    # -- checkpoint ---------------------------------------------------------------------------
    def write_checkpoint(self, arrays: Mapping[str, np.ndarray], meta: Mapping[str, Any], *,
                         folder: bool = True) -> None:
        """The arrays and the JSON metadata, in one npz written atomically. An array of bits (uint8, each 0
        or 1: the population, the best genome) is stored packed, 8 to a byte, as ``NAME.bitsW`` (W its last
        axis's length); :meth:`read_checkpoint` gives it back unpacked, and reads older checkpoints too."""
        stored = {"meta": np.array(json.dumps(meta, default=json_default)),
                  **{name: value for key, array in arrays.items() for name, value in [_packed(key, array)]}}
        # written straight into the file (no buffer as large as the checkpoint: 200 MB at 100,000 tables);
        # the last two are kept: one damaged file loses at most one generation
        atomic_write(self.path / "checkpoint.npz", lambda fh: np.savez(fh, **stored), folder=folder,
                     previous=self.path / "checkpoint.prev.npz")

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
                arrays = dict(_unpacked(k, data[k]) for k in data.files if k != "meta")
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


#: Bit arrays at least this long are packed in a checkpoint (a small one is not worth the scan).
PACK_AT_LEAST = 4096
_BITS = re.compile(r"^(.*)\.bits(\d+)$")


def _packed(key: str, array: np.ndarray) -> tuple[str, np.ndarray]:
    """``(key, array)`` as a checkpoint stores it: an array of 0/1 bytes packed 8 to a byte."""
    if (array.dtype == np.uint8 and array.ndim >= 1 and array.size >= PACK_AT_LEAST and array.shape[-1] > 0
            and not _BITS.match(key) and int(array.max()) <= 1):
        return f"{key}.bits{array.shape[-1]}", np.packbits(array, axis=-1)
    return key, array


def _unpacked(key: str, array: np.ndarray) -> tuple[str, np.ndarray]:
    found = _BITS.match(key)
    if found is None:
        return key, array
    return found.group(1), np.unpackbits(array, axis=-1, count=int(found.group(2)))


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
