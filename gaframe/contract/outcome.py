"""What an engine may see of an evaluation besides the fitness: :class:`Outcome`.

An engine that declares ``wants`` (a tuple of :data:`WANTS`) gets, each generation, an
``Outcome`` of the population it asked about, through ``engine.observe(outcome)``, called
just before ``engine.tell(fitness)``:

- ``behaviour``: (N, d) float64, each table's behaviour descriptor, the mean over the
  evaluation's episodes. The game defines it with ``behaviour(episodes) -> (E, d)``
  (``behaviour_names`` names the columns); a game without one gets the entries each
  episode used (``Episodes.visited``, 0 or 1 per entry): where the table's rules were read.
- ``usage``: (N, entries) float64, the share of the evaluation's episodes that read each
  entry: the credit a variation may give or withhold.
- ``info``: each numeric info column of the episodes, (N,) float64, the mean over them.
- ``credit``: (N, entries) float64, how well each table does from the moments it reads each
  entry, NaN where that is not known: the values a variation compares between tables, entry by
  entry (higher is better; the credit engine's policy switching). The game defines it with
  ``credit(episodes) -> (E, entries)`` (the Gymnasium bridge on a known transition table: the
  expected return from each state on, for every state), or None for episodes it knows no more
  of than the kernel does; without one it is the mean fitness of
  the episodes that read the entry, NaN where none did. Only tables at the same entry are
  compared, so its units are the game's.

An engine that wants none of these is never asked for them and costs nothing extra. The
kernel plays every table of the population for such an engine (the fitness cache keeps
fitness only), and counts them all as evaluations.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

from gaframe.contract.errors import PluginError

#: What an engine may ask for (``Engine.wants``).
WANTS = ("behaviour", "usage", "info", "credit")


@dataclass(frozen=True)
class Outcome:
    """What an evaluation saw of N tables besides their fitness (see the module's docstring)."""

    behaviour: np.ndarray | None = None
    usage: np.ndarray | None = None
    info: Mapping[str, np.ndarray] = field(default_factory=dict)
    behaviour_names: tuple[str, ...] = ()
    credit: np.ndarray | None = None

    @staticmethod
    def concatenate(parts: list[Outcome]) -> Outcome:
        """The outcomes of consecutive chunks of a population, as one (an evaluator's workers)."""
        first = parts[0]
        join = lambda name: None if getattr(first, name) is None else np.concatenate(  # noqa: E731
            [getattr(p, name) for p in parts])
        keys = [k for k in first.info if all(k in p.info for p in parts)]
        return Outcome(behaviour=join("behaviour"), usage=join("usage"),
                       info={k: np.concatenate([p.info[k] for p in parts]) for k in keys},
                       behaviour_names=first.behaviour_names, credit=join("credit"))

    def take(self, rows: np.ndarray) -> Outcome:
        """The same outcome with its tables in another order: table i of the result is table ``rows[i]``."""
        pick = lambda values: None if values is None else values[rows]  # noqa: E731
        return Outcome(behaviour=pick(self.behaviour), usage=pick(self.usage),
                       info={k: v[rows] for k, v in self.info.items()}, behaviour_names=self.behaviour_names,
                       credit=pick(self.credit))


def engine_wants(engine: Any, who: str) -> tuple[str, ...]:
    """An engine's ``wants``, checked: () when it has none."""
    wants = getattr(engine, "wants", ())
    if isinstance(wants, str) or not isinstance(wants, (tuple, list, frozenset, set)):
        raise PluginError("engine", f"wants must be a tuple of {', '.join(WANTS)}, got {wants!r}", who)
    unknown = [w for w in wants if w not in WANTS]
    if unknown:
        raise PluginError("engine", f"wants {unknown[0]!r}, which the kernel does not give (it gives: "
                                    f"{', '.join(WANTS)})", who)
    if wants and not callable(getattr(engine, "observe", None)):
        raise PluginError("engine", f"wants {', '.join(wants)} but has no observe(outcome) method", who)
    return tuple(w for w in WANTS if w in wants)


def check_behaviour(values: Any, count: int, who: str) -> np.ndarray:
    """A game's ``behaviour(episodes)``: a finite (count, d) array of numbers, d >= 1."""
    try:
        out = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError):
        raise PluginError("environment", f"behaviour(episodes) must return an array of numbers, got "
                                         f"{type(values).__name__}", who) from None
    if out.ndim == 1 and count == len(out):
        out = out[:, None]
    if out.ndim != 2 or out.shape[0] != count or out.shape[1] < 1:
        raise PluginError("environment", f"behaviour(episodes) must return shape ({count}, d), one row per "
                                         f"episode, got shape {out.shape}", who)
    if not np.all(np.isfinite(out)):
        raise PluginError("environment", "behaviour(episodes) returned a value that is not finite", who)
    return out


def check_credit(values: Any, count: int, entries: int, who: str) -> np.ndarray:
    """A game's ``credit(episodes)``: a (count, entries) array of numbers, each finite or NaN (not known)."""
    try:
        out = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError):
        raise PluginError("environment", f"credit(episodes) must return an array of numbers, got "
                                         f"{type(values).__name__}", who) from None
    if out.shape != (count, entries):
        raise PluginError("environment", f"credit(episodes) must return shape ({count}, {entries}), one row per "
                                         f"episode and one column per table entry, got shape {out.shape}", who)
    if np.isinf(out).any():
        raise PluginError("environment", "credit(episodes) returned an infinite value (NaN says: not known)", who)
    return out


def episode_credit(scores: np.ndarray, visited: np.ndarray) -> np.ndarray:
    """The kernel's credit for a game without ``credit(episodes)``: each episode's fitness at the entries it
    read, NaN at the others ((E,) scores and (E, entries) visited -> (E, entries))."""
    return np.where(np.asarray(visited, dtype=bool), np.asarray(scores, dtype=np.float64)[:, None], np.nan)


def table_credit(parts: list[np.ndarray]) -> np.ndarray:
    """The mean of each entry's known credits over a table's episodes (a list of (N, entries)), NaN where no
    episode knew it."""
    stacked = np.stack(parts)
    known = ~np.isnan(stacked)
    count = known.sum(axis=0)
    total = np.where(known, stacked, 0.0).sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(count > 0, total / np.maximum(count, 1), np.nan)


def check_curves(values: Any, who: str) -> dict[str, float]:
    """An engine's ``curves()``: a dict of names to numbers (history.csv's ``engine.NAME`` columns)."""
    number = (int, float, np.integer, np.floating)
    if not isinstance(values, Mapping) or not all(
            isinstance(k, str) and k and isinstance(v, number) and not isinstance(v, bool) for k, v in values.items()):
        raise PluginError("engine", f"curves() must return a dict of names to numbers, got {values!r}", who)
    return {k: float(v) for k, v in values.items()}
