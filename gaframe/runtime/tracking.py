"""A run's experiment trackers (``--track``): built from ``[track.NAME]``, called at the run's start,
after each generation and at its end, each mistake one line naming the tracker.

The kernel keeps what a tracker's ``start`` returns (its run id, say) in the run directory's
``tracking.json``, so ``gaframe resume`` hands it back and the tracker continues the same record.
A tracker never changes what a run plays: ``track`` is not part of what a resume must match.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from gaframe.contract.checks import raised
from gaframe.contract.errors import GaframeError
from gaframe.runtime.config import RunConfig
from gaframe.runtime.registry import Registry, check_options

STATE_FILE = "tracking.json"
#: Run-directory files a tracker is handed at the end (the checkpoint and the lock are the run's own).
KEPT = (".json", ".png", ".gif", ".mp4", ".csv", ".toml")
INTERNAL = {STATE_FILE, "checkpoint.npz", ".lock"}


def check_trackers(config: RunConfig, registry: Registry) -> None:
    """Each named tracker is installed and takes the options given: before anything is written."""
    for name, options in config.track.items():
        spec = registry.spec("tracker", name)
        check_options(spec.load(), options, f"tracker {spec.name!r}")


def kept_files(path: Path | None) -> list[Path]:
    """The run directory's files a tracker keeps, by name."""
    if path is None or not path.is_dir():
        return []
    return sorted(p for p in path.iterdir()
                  if p.is_file() and p.suffix in KEPT and p.name not in INTERNAL and not p.name.startswith("."))


class Tracking:
    """The run's trackers, in the order the configuration names them (none: every call is free)."""

    def __init__(self, config: RunConfig, registry: Registry) -> None:
        self.registry = registry
        self.names = list(config.track)
        self.options = {name: dict(options) for name, options in config.track.items()}
        self.trackers: list[tuple[str, Any]] = []
        self.started = False
        self.directory: Path | None = None
        self.states: dict[str, Any] = {}

    def __bool__(self) -> bool:
        return bool(self.names)

    def _who(self, name: str) -> str:
        return self.registry.label("tracker", name)

    def _call(self, name: str, tracker: Any, method: str, *args: Any) -> Any:
        try:
            return getattr(tracker, method)(*args)
        except GaframeError:
            raise
        except Exception as exc:  # noqa: BLE001 - the tracker's own failure, in one line naming it
            raise raised("tracker", exc, f" in {method}()").named(self._who(name)) from exc

    def start(self, view: Any, directory: Path | None) -> None:
        """Build each tracker and start it, with the state it left in ``directory`` if this run resumes."""
        states = self._read(directory)
        kept: dict[str, Any] = {}
        for name in self.names:
            tracker = self.registry.create("tracker", name, self.options[name])
            self.trackers.append((name, tracker))
            state = self._call(name, tracker, "start", view, states.get(name))
            if state:
                kept[name] = dict(state)
        self.started = True
        self.directory, self.states = directory, {**states, **kept}
        if directory is not None and kept:
            self._write(directory, self.states)

    def _update(self, name: str, state: Any) -> None:
        """A state a tracker returns from ``finish`` or ``failed`` (a run id it learnt since ``start``),
        merged into what ``tracking.json`` keeps for it."""
        if not isinstance(state, Mapping) or not state or self.directory is None:
            return
        self.states[name] = {**dict(self.states.get(name) or {}), **dict(state)}
        self._write(self.directory, self.states)

    def _write(self, directory: Path, states: dict[str, Any]) -> None:
        if not states:
            return
        try:
            text = json.dumps(states, indent=2, sort_keys=True)
        except TypeError as exc:
            raise GaframeError(f"a tracker's start must return JSON values ({exc})") from None
        (directory / STATE_FILE).write_text(text + "\n", encoding="utf-8")

    @staticmethod
    def _read(directory: Path | None) -> dict[str, Any]:
        if directory is None or not (directory / STATE_FILE).exists():
            return {}
        try:
            data = json.loads((directory / STATE_FILE).read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise GaframeError(f"{directory / STATE_FILE}: not readable ({exc}); remove it to track this run "
                               f"afresh") from None
        return data if isinstance(data, dict) else {}

    def log(self, stats: Any, fitness: np.ndarray) -> None:
        """A generation's row and fitness, to every tracker (the array read-only: they share it)."""
        fitness.flags.writeable = False
        for name, tracker in self.trackers:
            self._call(name, tracker, "log", stats, fitness)

    def finish(self, view: Any, result: Any, directory: Path | None) -> None:
        files = kept_files(directory)
        for name, tracker in self.trackers:
            self._update(name, self._call(name, tracker, "finish", view, result, list(files)))

    def wait(self, quiet: bool = False) -> None:
        """Until each tracker that sends in the background (``wait()``) has stored what it was sent:
        ``gaframe run``, ``resume`` and ``sweep`` call it before they exit, so a store's refusal is still
        an error line and exit status 2. ``quiet``: on the way out of a failed run, its error matters more.
        A mapping ``wait()`` returns (a run id the store gave) is merged into ``tracking.json``, as ``finish``'s."""
        for name, tracker in self.trackers:
            method = getattr(tracker, "wait", None)
            if method is None:
                continue
            if quiet:
                try:
                    self._update(name, method())
                except Exception:  # noqa: BLE001 - the run's own error is the one to say
                    pass
            else:
                self._update(name, self._call(name, tracker, "wait"))

    def failed(self, view: Any, status: str) -> None:
        """The run stopped without finishing (``interrupted``, ``failed``): told to each tracker that listens,
        quietly (the run's own error is the one to say)."""
        for name, tracker in self.trackers:
            method = getattr(tracker, "failed", None)
            if method is not None:
                try:
                    self._update(name, method(view, status))
                except Exception:  # noqa: BLE001 - the run's error matters more than the tracker's
                    pass


class SweepTracking(Tracking):
    """``gaframe sweep`` with trackers: each tracker's ``sweep_started(sweep)`` (where it has one) may give
    options that every run of the sweep then takes (its parent run's id); ``sweep_finished`` at the end."""

    def start_sweep(self, directory: Path, sweep: Mapping[str, Any]) -> dict[str, dict[str, Any]]:
        """The options each run of the sweep takes, by tracker: what its ``sweep_started`` returned, kept
        in the sweep directory's ``tracking.json`` so that ``--resume`` hands it back as ``sweep["resumed"]``."""
        states = self._read(directory)
        extra: dict[str, dict[str, Any]] = {}
        for name in self.names:
            tracker = self.registry.create("tracker", name, self.options[name])
            self.trackers.append((name, tracker))
            if hasattr(tracker, "sweep_started"):
                given = self._call(name, tracker, "sweep_started", {**sweep, "resumed": states.get(name)})
                if given:
                    extra[name] = dict(given)
        self._write(directory, {**states, **extra})
        return extra

    def finish_sweep(self, summary: list[dict[str, Any]], directory: Path) -> None:
        files = kept_files(directory)
        for name, tracker in self.trackers:
            if hasattr(tracker, "sweep_finished"):
                self._call(name, tracker, "sweep_finished", summary, list(files))


def attach(directory: Path, files: list[Path], registry: Registry | None = None) -> None:
    """Files made for a run after it ended (``gaframe replay``'s animation) go to each tracker that logged
    the run and takes them (an ``attach(state, files)`` method, called with what its ``start`` returned).
    A tracker that cannot take them is a one-line warning: the files are written either way."""
    import warnings

    states = Tracking._read(directory)
    if not states or not files:
        return
    from gaframe.runtime.registry import get_registry

    registry = registry or get_registry()
    try:
        track = RunConfig.load(directory / "config.toml").get("track", {})
    except GaframeError:
        track = {}
    for name, state in states.items():
        try:
            tracker = registry.create("tracker", name, dict(track.get(name, {})))
            method = getattr(tracker, "attach", None)
            if method is not None:
                method(state, list(files))
        except Exception as exc:  # noqa: BLE001 - the files are written; say what did not go along
            first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
            warnings.warn(f"{', '.join(p.name for p in files)} not sent to tracker {name!r}: {first}", stacklevel=2)
