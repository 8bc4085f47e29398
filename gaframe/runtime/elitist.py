"""The elitist as a person reads it (``elitist.json``), and its bits read back from a run directory."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from gaframe.contract.checks import raised
from gaframe.contract.errors import GaframeError, PluginError
from gaframe.runtime.directory import RunDirectory
from gaframe.runtime.problem import Task


def load_elitist_bits(path: str | Path) -> np.ndarray:
    """The elitist genome of a finished run directory."""
    data = RunDirectory.open(path).read_json("elitist.json")
    bits = data.get("bits", "")
    if not bits or set(bits) - {"0", "1"}:
        raise GaframeError(f"{path}: elitist.json holds no bit string")
    return np.frombuffer(bits.encode(), dtype=np.uint8) - ord("0")


def _reported(task: Task, kind: str, method: Any, name: str) -> Any:
    """``method`` with anything it raises, or a non-str it returns, reported as its component's."""
    if method is None:
        return None

    def call(value: Any) -> str:
        try:
            out = method(value)
        except GaframeError:
            raise
        except Exception as exc:  # noqa: BLE001
            raise raised(kind, exc, f" in {name}({value!r})").named(task.who(kind)) from exc
        if not isinstance(out, str):
            raise PluginError(kind, f"{name}({value!r}) must return a str, got {out!r}", task.who(kind))
        return out

    return call


#: Tables larger than this are written slimmed: only the entries the elitist used (all are in ``bits``).
FULL_TABLE_ENTRIES = 256


def describe_elitist(task: Task, genome: np.ndarray, fitness: float, episodes: list) -> dict[str, Any]:
    """The elitist as a person reads it: perception code -> action names, used entries marked.

    A table of more than FULL_TABLE_ENTRIES entries keeps only the used ones (the paper's
    slimming); ``bits`` always holds the whole table.
    """
    layout = task.layout
    codes = layout.decode(genome)
    used = np.zeros(layout.entries, dtype=bool)
    for episode in episodes:
        used |= episode.visited
    names = list(task.codec.names)
    describe = _reported(task, "perception", getattr(task.perception, "describe", None), "describe")
    describe_series = _reported(task, "codec", getattr(task.codec, "describe_series", None), "describe_series")
    table: dict[str, Any] = {}
    slim = layout.entries > FULL_TABLE_ENTRIES
    for s in (np.flatnonzero(used) if slim else range(layout.entries)):
        key = format(s, f"0{layout.n}b") if layout.n else "-"
        actions = [names[c] for c in codes[s]]
        entry: dict[str, Any] = {"actions": actions, "used": bool(used[s])}
        if describe is not None:
            entry["perception"] = describe(s)
        if describe_series is not None:
            entry["series"] = describe_series([int(c) for c in codes[s]])  # Python ints, as explain passes
        table[key] = entry
    return {
        "fitness": fitness,
        "layout": layout.to_dict(),
        "perception": task.problem.perception,
        "codec": task.problem.codec,
        "entries": layout.entries,
        "used_entries": int(used.sum()),
        "table_slimmed": slim,
        "rules": [f"{v.get('perception', k)} -> {v.get('series', ', '.join(v['actions']))}"
                  for k, v in table.items() if v["used"]],
        "table": table,
        "bits": "".join(map(str, np.asarray(genome, dtype=np.uint8).tolist())),
    }
