"""Slimmed controllers: a run's elitist reduced to the entries it used, plus a default.

``gaframe slim RUN --out FILE`` writes a JSON controller; ``gaframe eval --controller FILE``
rebuilds the full table (every entry not in the file plays the default series) and plays
it. Since the dropped entries were never perceived in the run's episodes, the slimmed
controller plays exactly the run's episodes on the run's own setting and episode seed.

The file (``format = "gaframe-controller"``, ``version = 1``)::

    {
      "format": "gaframe-controller", "version": 1,
      "source": "runs/platformer-X", "fitness": 1.0,
      "layout": {"n": 12, "k": 2, "m": 1},
      "setting": {"env": ..., "perception": ..., "codec": ..., "fitness": ..., "series_length": 1,
                  "episodes": 1, "options": {"env": {...}, "perception": {...}, ...}},
      "seed": 123456,                    # the episode seed the elitist earned its fitness with
      "default": {"rule": "most-frequent", "codes": [1], "actions": ["right"]},
      "entries": {"000000000000": {"codes": [1], "actions": ["right"], "perception": "...", "decisions": 481}, ...}
    }

Entries are keyed by the perception code's n bits (most significant first). Only
``layout``, ``default.codes``, each entry's ``codes`` and ``setting``/``seed`` are read back;
``actions``, ``perception`` and ``decisions`` are there to be read by a person.

The default for codes never seen (``--default``): ``most-frequent`` (the series of the
entry that made the most decisions), or a series given by action names or codes, one per
position, separated by commas (``right`` or ``1``; one action is repeated m times).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from gaframe.contract.errors import GaframeError
from gaframe.contract.table import TableLayout
from gaframe.runtime.config import RunConfig

FORMAT = "gaframe-controller"
VERSION = 1


@dataclass
class Controller:
    """A slimmed table: the used entries' series, and the series every other code plays."""

    layout: TableLayout
    entries: dict[int, list[int]]
    default: list[int]
    setting: dict[str, Any]
    seed: int
    data: dict[str, Any]

    def table(self) -> np.ndarray:
        """The full (2**n, m) table of action codes."""
        table = np.tile(np.asarray(self.default, dtype=np.int64), (self.layout.entries, 1))
        for code, series in self.entries.items():
            table[code] = series
        return table

    def genome(self) -> np.ndarray:
        return self.layout.encode(self.table())


def parse_default(text: str, layout: TableLayout, names: list[str]) -> list[int] | None:
    """``--default``: None for most-frequent, else m codes from names or numbers."""
    if text == "most-frequent":
        return None
    parts = [p.strip() for p in text.split(",")]
    codes = []
    for part in parts:
        if part in names:
            codes.append(names.index(part))
        elif part.isdigit() and int(part) < (1 << layout.k):
            codes.append(int(part))
        else:
            raise GaframeError(f"--default {text!r}: {part!r} is no action; name one of {', '.join(names)}, "
                               f"or a code in [0, {1 << layout.k}), or most-frequent")
    if len(codes) == 1:
        codes = codes * layout.m
    if len(codes) != layout.m:
        raise GaframeError(f"--default {text!r}: a series has m = {layout.m} actions (or give one, repeated); "
                           f"got {len(codes)}")
    return codes


def slim(run_dir: str | Path, out: str | Path, default: str = "most-frequent") -> dict[str, Any]:
    """Write the slimmed controller of a finished run to ``out`` (a new ``.json`` file)."""
    from gaframe.runtime.directory import json_default, new_file, writing_new
    from gaframe.tools.explain import describers, key_of, open_elitist, played

    out = new_file(out, (".json",), "--out")  # never one that exists; its folder must be there and writable
    elitist = open_elitist(run_dir)
    task, layout = elitist.task, elitist.task.layout
    names = list(task.codec.names)
    chosen = parse_default(default, layout, names)
    _, counts = played(task, elitist.genome, elitist.seed)
    table = layout.decode(elitist.genome)
    describe, _ = describers(task)
    used = [int(s) for s in np.flatnonzero(counts)]
    if chosen is None:
        top = min(used, key=lambda s: (-int(counts[s]), s))
        chosen, rule = [int(c) for c in table[top]], "most-frequent"
    else:
        rule = "given"
    cfg = elitist.config
    data = {
        "format": FORMAT,
        "version": VERSION,
        "source": str(run_dir),
        "fitness": elitist.recorded_fitness,
        "layout": layout.to_dict(),
        "setting": {"env": cfg.env, "perception": cfg.perception, "codec": cfg.codec, "fitness": cfg.fitness,
                    "series_length": cfg.series_length, "episodes": cfg.episodes,
                    "options": {k: dict(v) for k, v in cfg.options.items()
                                if k in ("env", "perception", "codec", "fitness") and v}},
        "seed": elitist.seed,
        "entries_total": layout.entries,
        "entries_used": len(used),
        "default": {"rule": rule, "codes": chosen, "actions": [names[c] for c in chosen]},
        "entries": {key_of(layout, s): {"codes": [int(c) for c in table[s]],
                                        "actions": [names[int(c)] for c in table[s]],
                                        "perception": describe(s), "decisions": int(counts[s])}
                    for s in used},
    }
    with writing_new(out, "--out") as tmp:  # written beside, then linked: a file made meanwhile is never replaced
        tmp.write_text(json.dumps(data, indent=2, default=json_default) + "\n", encoding="utf-8")
    return data


def load(path: str | Path) -> Controller:
    """Read a controller file; anything wrong with it is one line naming the file."""
    path = Path(path)

    def bad(what: str) -> GaframeError:
        return GaframeError(f"{path}: {what}; not a controller file written by gaframe slim, or a damaged one")

    from gaframe.runtime.directory import load_json

    data = load_json(path, f"controller file {str(path)!r} does not exist", bad)
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise bad(f"no \"format\": \"{FORMAT}\"")
    if data.get("version") != VERSION:
        raise bad(f"version {data.get('version')!r}; this gaframe reads version {VERSION}")
    raw = data.get("layout")
    if not isinstance(raw, dict) or not all(isinstance(raw.get(x), int) and not isinstance(raw.get(x), bool)
                                            for x in "nkm"):
        raise bad("\"layout\" must hold integers n, k and m")
    try:
        layout = TableLayout(raw["n"], raw["k"], raw["m"])
    except GaframeError as exc:
        raise bad(str(exc)) from None

    def series(value: Any, where: str) -> list[int]:
        codes = value.get("codes") if isinstance(value, dict) else None
        if (not isinstance(codes, list) or len(codes) != layout.m
                or not all(isinstance(c, int) and not isinstance(c, bool) and 0 <= c < (1 << layout.k)
                           for c in codes)):
            raise bad(f"{where} must hold \"codes\": {layout.m} action codes in [0, {1 << layout.k}), "
                      f"got {codes!r}")
        return list(codes)

    default = series(data.get("default"), "\"default\"")
    raw_entries = data.get("entries")
    if not isinstance(raw_entries, dict):
        raise bad("\"entries\" must be an object keyed by perception codes")
    entries: dict[int, list[int]] = {}
    for key, value in raw_entries.items():
        if layout.n == 0 and key == "-":
            code = 0
        elif len(key) != layout.n or set(key) - {"0", "1"}:
            raise bad(f"entry key {key!r} is not a perception code of n = {layout.n} bits")
        else:
            code = int(key, 2)
        entries[code] = series(value, f"entry {key!r}")
    setting = data.get("setting")
    if (not isinstance(setting, dict) or not isinstance(setting.get("env"), str)
            or not isinstance(setting.get("options", {}), dict)):
        raise bad("\"setting\" must name the env it was slimmed on")
    seed = data.get("seed", 0)
    if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
        raise bad(f"\"seed\" must be an integer >= 0, got {seed!r}")
    return Controller(layout, entries, default, setting, seed, data)


def controller_config(controller: Controller, path: str | Path, env: str | None, sets: dict[str, dict[str, Any]],
                      registry: Any = None) -> RunConfig:
    """The setting ``gaframe eval --controller`` plays.

    The controller's own (env, its options, perception, codec, fitness, m, episodes)
    unless ``env`` names another game: then that game's defaults, at the controller's m.
    ``sets`` (``--set``) change options either way.
    """
    from gaframe.runtime.registry import get_registry

    registry = registry or get_registry()
    setting = controller.setting
    recorded = registry.get("environment", setting["env"]) if _known(registry, setting["env"]) else None
    if env is None and recorded is None:
        raise GaframeError(f"{path}: the controller was slimmed on environment {setting['env']!r}, which is not "
                           f"installed; pass --env NAME")
    same = env is None or (recorded is not None and registry.get("environment", env) is recorded)
    if same:
        fields = {k: setting[k] for k in ("perception", "codec", "fitness", "series_length", "episodes")
                  if setting.get(k) is not None}
        try:
            config = RunConfig.from_mapping({"env": env or setting["env"], **fields,
                                             "options": setting.get("options", {})}, where=str(path))
        except GaframeError as exc:
            raise GaframeError(f"{path}: \"setting\": {exc}") from None
    else:
        registry.get("environment", env)  # an unknown name: one line with the closest known
        config = RunConfig(env=env, series_length=controller.layout.m)  # type: ignore[arg-type]
    return config.with_options(sets).resolved(registry)


def _known(registry: Any, name: str) -> bool:
    try:
        registry.get("environment", name)
    except GaframeError:
        return False
    return True
