"""What an observer hook receives: a generation's row (:class:`GenerationStats`), the run's result
(:class:`RunResult`, what ``result.json`` holds) and a read-only view of the run (:class:`RunView`).

Plain data: the contract hands these to plugins and knows nothing of the runtime that fills them.
"""

from __future__ import annotations

import dataclasses
import functools
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from gaframe.contract.errors import deprecated


@dataclass(frozen=True)
class GenerationStats:
    """One row of ``history.csv``, handed to observers after each generation."""

    generation: int
    best: float
    mean: float
    std: float
    evaluations: int
    seconds: float
    generations: int
    round: int = 1

    @property
    def seconds_left(self) -> float:
        """Time left if the run goes to its generation limit."""
        return self.seconds / self.generation * (self.generations - self.generation)

    def row(self) -> dict[str, Any]:
        return {name: getattr(self, name) for name in _row_names(type(self))}

    @classmethod
    def of(cls, row: dict[str, Any], generations: int, checked: bool = False) -> GenerationStats:
        """The stats of a history row: what ``cls(**row, generations=generations)`` makes, without the
        frozen dataclass's per-field ``__init__`` (the run makes one a generation). ``checked``: the
        row's keys are the fields' names in their order (the run's own rows)."""
        if not checked and _row_names(cls) != tuple(row):
            return cls(**row, generations=generations)
        stats = object.__new__(cls)
        stats.__dict__.update(row, generations=generations)
        return stats


@functools.cache
def _row_names(cls: type) -> tuple[str, ...]:
    return tuple(f.name for f in dataclasses.fields(cls) if f.name != "generations")


@dataclass
class RunResult:
    """What ``result.json`` holds."""

    best_fitness: float
    solved: bool
    generation_solved: int | None
    generations: int
    evaluations: int
    seed: int
    wall_seconds: float
    versions: dict[str, str]
    directory: str
    elitist_seed: int = 0
    scenario_fitness: list[float] = field(default_factory=list)
    validation_fitness: float | None = None
    validation_evaluations: int = 0
    deterministic: bool = True
    evaluation_path: str = "reference"
    round: int = 1
    round_starts: list[int] = field(default_factory=lambda: [0])
    test_fitness: float | None = None  # the elitist on the held-out scenarios (env option test=)
    test_scenario_fitness: list[float] = field(default_factory=list)
    test_scenarios: list[str] = field(default_factory=list)
    #: what decided ``solved``: ``"training"`` (a deterministic game: its episodes are its value),
    #: ``"exact"`` (the game's batch path computed each table's expected episode, ``batch_exact``) or
    #: ``"held-out"`` (the mean over at least 100 held-out evaluations, spent as ``confirmation_evaluations``)
    solved_on: str = "training"
    confirmation_evaluations: int = 0


class RunView:
    """What an observer hook sees of a run: read-only.

    ``config`` (the resolved, frozen ``RunConfig``), ``directory`` (with ``.path``),
    ``path``, ``layout``, ``generation``, ``best_fitness``, ``history`` (a tuple of
    rows) and ``evaluation_path``. It cannot change the run.
    """

    __slots__ = ("_run",)

    def __init__(self, run: Any) -> None:
        """``run``: the runtime's run, whose attributes of these names the view reads."""
        object.__setattr__(self, "_run", run)

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError(f"a run seen by an observer is read-only (cannot set {name!r})")

    config = property(lambda self: self._run.config)
    layout = property(lambda self: self._run.layout)
    generation = property(lambda self: self._run.generation)
    best_fitness = property(lambda self: self._run.best_fitness)
    history = property(lambda self: tuple(dict(row) for row in self._run.history))
    evaluation_path = property(lambda self: self._run.task.path)

    @property
    def params(self) -> dict[str, Any]:
        """The resolved configuration, flat (``options.env.course``), each value a string, number or
        bool (lists as their JSON): what a tracker logs as the run's parameters."""
        return flat_params(self._run.config.to_dict())

    @property
    def path(self) -> Path | None:
        return self._run.directory.path if self._run.directory is not None else None

    @property
    def directory(self) -> Any:
        return _DirectoryView(self.path)

    @property
    def task(self) -> Any:
        """Deprecated (0.1): the live task. Read ``config``, ``layout`` and ``evaluation_path`` instead."""
        caller = sys._getframe(1).f_globals.get("__name__", "an observer")
        deprecated(f"{caller}: run.task in an observer hook is deprecated since gaframe 0.2; read run.config, "
                   f"run.layout, run.path and run.evaluation_path of the read-only view instead")
        return self._run.task


def flat_params(config: dict[str, Any]) -> dict[str, Any]:
    """``{"options": {"env": {"course": "oval"}}}`` -> ``{"options.env.course": "oval"}``; the tracking
    options themselves are left out (they say where a run is logged, not what it plays)."""
    import json

    flat: dict[str, Any] = {}

    def walk(prefix: str, value: Any) -> None:
        if isinstance(value, dict) and value:
            for key, inner in value.items():
                walk(f"{prefix}.{key}" if prefix else str(key), inner)
        elif isinstance(value, (str, int, float, bool)):
            flat[prefix] = value
        else:
            flat[prefix] = json.dumps(value, default=str)

    walk("", {k: v for k, v in config.items() if k != "track"})
    return flat


@dataclass(frozen=True)
class _DirectoryView:
    path: Path | None
