"""What a run's elitist learned: its used entries in words, how often each fired, and an ablation.

``gaframe explain RUN`` replays the elitist on the episodes it earned its fitness with
(the run's ``elitist_seed``), counts the decisions each table entry made, and then, for
every entry it used, replaces that entry's action series by each alternative and
evaluates every such variant table through the kernel's normal evaluation path
(:meth:`gaframe.evaluation.Task.evaluate` by the run's evaluator, so a game's batch path
plays them all at once). An entry is *essential* when every alternative tried loses
fitness.

Which alternatives are tried (``alternatives=``):

- ``all``: every other series of the entry, ``2**(k*m) - 1`` of them;
- ``positions``: each action position of the series over its ``2**k - 1`` other codes,
  the other positions kept: ``m * (2**k - 1)`` variants;
- ``auto`` (the default): ``all`` when an entry has at most :data:`ALL_SERIES_MAX` series
  (k * m <= 8: every built-in game at its default m), else ``positions``.

In each, codes that decode to the same action (the vehicle's code 3 plays "straight", as
code 0 does) count as one action, so a variant that plays what the entry plays is not tried.

The perception's optional ``describe(code) -> str`` names a code in words (the bit
pattern when it has none); the codec's optional ``describe_series(codes) -> str`` names
a series (the action names joined by ", " when it has none).
"""

from __future__ import annotations

import csv
import io
import itertools
import json
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from gaframe.contract.episodes import Episode
from gaframe.contract.errors import GaframeError
from gaframe.contract.table import TableLayout
from gaframe.runtime.config import RunConfig
from gaframe.runtime.evaluators import default_evaluator
from gaframe.runtime.problem import Problem, Task

#: ``alternatives="auto"`` tries every series of an entry when it has at most this many.
ALL_SERIES_MAX = 256

#: Variant tables evaluated in one call of the evaluator (bounds the memory a batch needs).
CHUNK = 512

ALTERNATIVES = ("auto", "all", "positions")


@dataclass
class Alternative:
    """One variant: the entry's series replaced by ``codes``, and the fitness the table then earns."""

    codes: list[int]
    actions: list[str]
    fitness: float


@dataclass
class EntryReport:
    code: int
    key: str
    perception: str
    codes: list[int]
    actions: list[str]
    series: str
    decisions: int
    base: float = 0.0  #: the elitist's own fitness, evaluated in the same batch as the variants
    alternatives: list[Alternative] = field(default_factory=list)

    @property
    def losing(self) -> int:
        return sum(1 for a in self.alternatives if a.fitness < self.base)

    @property
    def essential(self) -> bool:
        return bool(self.alternatives) and self.losing == len(self.alternatives)

    @property
    def worst(self) -> float | None:
        return min((a.fitness for a in self.alternatives), default=None)

    @property
    def best(self) -> float | None:
        return max((a.fitness for a in self.alternatives), default=None)


@dataclass
class Explanation:
    run: str
    env: str
    perception: str
    codec: str
    fitness_name: str
    layout: TableLayout
    fitness: float
    recorded_fitness: float
    seed: int
    evaluation_path: str
    evaluator: str
    mode: str
    entries: list[EntryReport]
    variants: int
    scenarios: list[str] = field(default_factory=list)
    aggregate: str = "mean"

    @property
    def used(self) -> int:
        return len(self.entries)

    @property
    def essential(self) -> int:
        return sum(e.essential for e in self.entries)

    def most_frequent(self) -> EntryReport | None:
        """The entry that made the most decisions (ties: the lowest code)."""
        return min(self.entries, key=lambda e: (-e.decisions, e.code), default=None)

    # -- output ---------------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        return {
            "run": self.run,
            "env": self.env,
            "perception": self.perception,
            "codec": self.codec,
            "fitness_function": self.fitness_name,
            "layout": self.layout.to_dict(),
            "scenarios": self.scenarios,
            "aggregate": self.aggregate,
            "fitness": self.fitness,
            "recorded_fitness": self.recorded_fitness,
            "elitist_seed": self.seed,
            "evaluation_path": self.evaluation_path,
            "evaluator": self.evaluator,
            "alternatives": self.mode,
            "variants_evaluated": self.variants,
            "entries_total": self.layout.entries,
            "entries_used": self.used,
            "entries_essential": self.essential,
            "entries": [
                {"code": e.code, "key": e.key, "perception": e.perception, "codes": e.codes, "actions": e.actions,
                 "series": e.series, "decisions": e.decisions, "essential": e.essential,
                 "alternatives_losing": e.losing, "alternatives_tried": len(e.alternatives),
                 "worst_fitness": e.worst, "best_alternative_fitness": e.best,
                 "ablation": [asdict(a) for a in e.alternatives]}
                for e in self.entries
            ],
        }

    def summary(self) -> str:
        how = ("every other series" if self.mode == "all" else
               f"each of the {self.layout.m} positions over its other actions, the rest kept")
        return (f"{self.used} of {self.layout.entries} entries used, {self.essential} essential "
                f"(every alternative loses fitness; tried: {how}, {self.variants} variant tables, "
                f"{self.evaluation_path} path)")

    def header(self) -> str:
        again = "" if self.fitness == self.recorded_fitness else f" (the run recorded {self.recorded_fitness:.4f})"
        where = ""
        if self.scenarios:
            combined = f", {self.aggregate} over them" if len(self.scenarios) > 1 else ""
            where = f" ({', '.join(self.scenarios)}{combined})"
        return (f"{self.run}: {self.env}{where}, perception {self.perception}, codec {self.codec}, fitness "
                f"{self.fitness_name}, n={self.layout.n} k={self.layout.k} m={self.layout.m}; "
                f"elitist fitness {self.fitness:.4f}{again}")

    def _ablation_text(self, e: EntryReport) -> str:
        if not e.alternatives:
            return "-"
        if len(e.alternatives) <= 7:
            return "; ".join(f"{', '.join(a.actions)} {a.fitness:.4f}" for a in e.alternatives)
        return f"{e.losing}/{len(e.alternatives)} lose, worst {e.worst:.4f}, best {e.best:.4f}"

    def rows(self) -> list[list[str]]:
        return [[e.key, e.perception, e.series, str(e.decisions), "yes" if e.essential else "no",
                 self._ablation_text(e)] for e in self.entries]

    HEAD = ["code", "perception", "actions", "decisions", "essential", "fitness with the entry replaced"]

    def text(self) -> str:
        rows = [self.HEAD, *self.rows()]
        widths = [max(len(r[i]) for r in rows) for i in range(len(self.HEAD) - 1)]
        lines = [self.header(), self.summary(), ""]
        for r in rows:
            lines.append("  ".join(c.ljust(w) for c, w in zip(r, widths)) + "  " + r[-1])
        return "\n".join(lines)

    def markdown(self) -> str:
        esc = lambda s: s.replace("|", "\\|")  # noqa: E731
        lines = [self.header(), "", self.summary(), "", "| " + " | ".join(self.HEAD) + " |",
                 "| " + " | ".join("---" for _ in self.HEAD) + " |"]
        lines += ["| " + " | ".join(esc(c) if i else f"`{c}`" for i, c in enumerate(r)) + " |" for r in self.rows()]
        return "\n".join(lines)

    def csv(self) -> str:
        buf = io.StringIO()
        writer = csv.writer(buf, lineterminator="\n")
        writer.writerow(["code", "key", "perception", "actions", "decisions", "essential", "alternatives_tried",
                         "alternatives_losing", "worst_fitness", "best_alternative_fitness", "fitness", "ablation"])
        for e in self.entries:
            writer.writerow([e.code, e.key, e.perception, " ".join(str(c) for c in e.codes), e.decisions,
                             int(e.essential), len(e.alternatives), e.losing, _num(e.worst), _num(e.best),
                             _num(self.fitness),
                             ";".join(f"{'-'.join(map(str, a.codes))}={a.fitness!r}" for a in e.alternatives)])
        return buf.getvalue()

    def render(self, fmt: str) -> str:
        if fmt == "json":
            return json.dumps(self.to_dict(), indent=2)
        if fmt == "csv":
            return self.csv().rstrip("\n")
        if fmt == "markdown":
            return self.markdown()
        return self.text()


def _num(value: float | None) -> str:
    return "" if value is None else repr(value)


# -- the run ------------------------------------------------------------------------------------
@dataclass
class Elitist:
    """A finished run's elitist, ready to replay: its resolved config, task, genome and episode seed."""

    path: str
    config: RunConfig
    task: Task
    genome: np.ndarray
    seed: int
    recorded_fitness: float


def open_elitist(run_dir: str | Path) -> Elitist:
    """A finished run directory's elitist, built as the run built it (one line when it cannot be)."""
    from gaframe.runtime.compose import check_pairing
    from gaframe.runtime.directory import RunDirectory
    from gaframe.runtime.elitist import load_elitist_bits
    from gaframe.runtime.registry import get_registry

    directory = RunDirectory.open(run_dir)
    config = RunConfig.from_mapping(RunConfig.load(directory.config_path), where=str(directory.config_path))
    result = directory.read_json("result.json", keys=("best_fitness",))
    config = config.resolved()
    check_pairing(config, get_registry())
    task = Problem.of(config).build()
    genome = load_elitist_bits(run_dir)
    if genome.shape[0] != task.layout.genome_length:
        raise GaframeError(f"{run_dir}: the elitist has {genome.shape[0]} bits; the run's setting needs "
                           f"{task.layout.genome_length}")
    return Elitist(str(run_dir), config, task, genome, int(result.get("elitist_seed", 0)),
                   float(result["best_fitness"]))


class _Counting:
    """A perception that counts the codes it gives: one per decision, as the rollout asks once per decision."""

    def __init__(self, perception: Any, entries: int) -> None:
        self.perception = perception
        self.n = perception.n
        self.counts = np.zeros(entries, dtype=np.int64)

    def __call__(self, observation: Any) -> Any:
        code = self.perception(observation)
        try:
            if 0 <= int(code) < len(self.counts):
                self.counts[int(code)] += 1
        except (TypeError, ValueError):
            pass  # the rollout reports the bad code, naming the perception
        return code

    def __getattr__(self, name: str) -> Any:  # anything else the game or kernel reads: the perception's own
        if name == "perception":
            raise AttributeError(name)
        return getattr(self.perception, name)


def played(task: Task, genome: np.ndarray, seed: int) -> tuple[list[Episode], np.ndarray]:
    """:meth:`Task.play`'s episodes, and how many decisions each entry made over all of them.

    The task's perception is wrapped for the replay (and put back after it): the rollout
    asks it once per decision, so counting its answers counts decisions.
    """
    counting = _Counting(task.perception, task.layout.entries)
    original, task.perception = task.perception, counting
    try:
        episodes = task.play(genome, seed)
    finally:
        task.perception = original
    return episodes, counting.counts


def series_alternatives(layout: TableLayout, codes: list[int], mode: str,
                        canon: list[int] | None = None) -> list[tuple[int, ...]]:
    """The other series tried for an entry holding ``codes``, in a fixed order.

    ``canon[c]`` is the lowest code that plays the same action as code c (the vehicle's
    code 3 is "straight", as code 0 is): only those codes are tried, and a series that
    plays the same actions as the original is no alternative.
    """
    if mode not in ALTERNATIVES:
        raise GaframeError(f"alternatives must be one of {', '.join(ALTERNATIVES)}, got {mode!r}")
    canon = canon or list(range(1 << layout.k))
    original = tuple(int(c) for c in codes)
    plays = tuple(canon[c] for c in original)
    actions = sorted(set(canon))
    if resolve_mode(layout, mode) == "all":
        return [s for s in itertools.product(actions, repeat=layout.m) if s != plays]
    out = []
    for j in range(layout.m):
        for c in actions:
            if c != plays[j]:
                out.append(original[:j] + (c,) + original[j + 1:])
    return out


def canonical_codes(task: Task) -> list[int]:
    """For each action code, the lowest code whose decoded action equals it (compared with ``==``)."""
    count = 1 << task.layout.k
    try:
        decoded = [task.codec.decode(c) for c in range(count)]
    except Exception:  # noqa: BLE001 - a codec that cannot decode every code: every code is its own
        return list(range(count))

    def equal(x: Any, y: Any) -> bool:
        try:
            if isinstance(x, np.ndarray) or isinstance(y, np.ndarray):
                return bool(np.array_equal(x, y))
            return type(x) is type(y) and bool(x == y)
        except Exception:  # noqa: BLE001
            return False

    return [next(a for a in range(b + 1) if equal(decoded[a], decoded[b])) for b in range(count)]


def resolve_mode(layout: TableLayout, mode: str) -> str:
    if mode == "auto":
        return "all" if (1 << (layout.k * layout.m)) <= ALL_SERIES_MAX else "positions"
    return mode


def variant_genomes(layout: TableLayout, genome: np.ndarray, changes: list[tuple[int, tuple[int, ...]]]) -> np.ndarray:
    """One genome per (entry, series): the elitist with that entry's series replaced."""
    out = np.repeat(np.asarray(genome, dtype=np.uint8)[None, :], len(changes), axis=0)
    shifts = np.arange(layout.k - 1, -1, -1)
    for i, (s, series) in enumerate(changes):
        bits = ((np.asarray(series, dtype=np.int64)[:, None] >> shifts) & 1).astype(np.uint8).ravel()
        out[i, s * layout.entry_bits:(s + 1) * layout.entry_bits] = bits
    return out


def describers(task: Task) -> tuple[Any, Any]:
    """The perception's ``describe`` and the codec's ``describe_series``, or the fallbacks."""
    from gaframe.runtime.elitist import _reported

    layout = task.layout
    names = list(task.codec.names)
    describe = _reported(task, "perception", getattr(task.perception, "describe", None), "describe")
    describe_series = _reported(task, "codec", getattr(task.codec, "describe_series", None), "describe_series")
    bits = lambda s: format(s, f"0{layout.n}b") if layout.n else "-"  # noqa: E731
    return (describe or (lambda s: f"code {bits(s)}"),
            describe_series or (lambda codes: ", ".join(names[c] for c in codes)))


def key_of(layout: TableLayout, code: int) -> str:
    return format(code, f"0{layout.n}b") if layout.n else "-"


def explain(run_dir: str | Path, *, alternatives: str = "auto", evaluator: str | None = None,
            registry: Any = None) -> Explanation:
    """Explain a finished run's elitist: see the module's docstring."""
    from gaframe.runtime.registry import get_registry

    if alternatives not in ALTERNATIVES:
        raise GaframeError(f"--alternatives must be one of {', '.join(ALTERNATIVES)}, got {alternatives!r}")
    registry = registry or get_registry()
    elitist = open_elitist(run_dir)
    task, layout, genome = elitist.task, elitist.task.layout, elitist.genome
    _, counts = played(task, genome, elitist.seed)
    describe, describe_series = describers(task)
    names = list(task.codec.names)
    table = layout.decode(genome)
    mode = resolve_mode(layout, alternatives)
    used = [int(s) for s in np.flatnonzero(counts)]
    canon = canonical_codes(task)
    changes = [(s, alt) for s in used for alt in series_alternatives(layout, list(table[s]), mode, canon)]
    fitness = evaluate(elitist, np.concatenate([genome[None, :], variant_genomes(layout, genome, changes)]),
                       evaluator, registry)
    base = float(fitness[0])
    reports = {}
    for s in used:
        codes = [int(c) for c in table[s]]
        reports[s] = EntryReport(code=s, key=key_of(layout, s), perception=describe(s), codes=codes,
                                 actions=[names[c] for c in codes], series=describe_series(codes),
                                 decisions=int(counts[s]), base=base)
    for (s, alt), value in zip(changes, fitness[1:].tolist()):
        reports[s].alternatives.append(Alternative(list(alt), [names[c] for c in alt], float(value)))
    entries = sorted(reports.values(), key=lambda e: (-e.decisions, e.code))
    cfg = elitist.config
    return Explanation(run=str(run_dir), env=str(cfg.env), perception=str(cfg.perception),
                       codec=str(cfg.codec), fitness_name=str(cfg.fitness), layout=layout, fitness=base,
                       recorded_fitness=elitist.recorded_fitness, seed=elitist.seed, evaluation_path=task.path,
                       evaluator=str(evaluator or cfg.evaluator or default_evaluator(task)), mode=mode,
                       entries=entries, variants=len(changes),
                       scenarios=[task.scenario_name(i) for i in range(task.scenarios)], aggregate=task.aggregate)


def evaluate(elitist: Elitist, genomes: np.ndarray, evaluator: str | None, registry: Any) -> np.ndarray:
    """Fitness of each genome on the elitist's episode seed, by the evaluator a run would use, in chunks."""
    from gaframe.contract.checks import check_fitness

    cfg = elitist.config
    name = evaluator or cfg.evaluator or default_evaluator(elitist.task)
    options = cfg.options.get("evaluator", {}) if name == cfg.evaluator else {}
    problem = Problem.of(cfg, registry)
    if registry.qualified(registry.get("evaluator", name)) == "gaframe:serial":
        evaluate_chunk = elitist.task.evaluate  # the serial evaluator is this very call; reuse the built task
        close = None
    else:
        live = registry.create("evaluator", name, options, problem=problem)
        evaluate_chunk, close = live.evaluate, live.close
    try:
        parts = [evaluate_chunk(genomes[i:i + CHUNK], elitist.seed) for i in range(0, len(genomes), CHUNK)]
        values = np.concatenate([np.asarray(p, dtype=np.float64) for p in parts])
        return check_fitness(values, len(genomes))
    finally:
        if close is not None:
            close()
