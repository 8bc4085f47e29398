"""One run: compose the parts, loop generations, tell observers, write the run directory.

Everything a user can get wrong is checked in :class:`Run`'s constructor,
before the run directory exists; :meth:`Run.execute` then only runs.

Random streams come from one master seed through ``numpy.random.SeedSequence``:
``[seed, 0]`` drives the engine, ``[seed, 1, generation]`` gives the seed of a
generation, from which every episode of an evaluation derives its own. Fitness therefore depends on the genome, the seed and
the generation only: not on the evaluator or the number of its workers, and a
resumed run continues exactly where it stopped.
"""

from __future__ import annotations

import dataclasses
import functools
import inspect
import json
import math
import shutil
import sys
import threading
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Callable, NamedTuple

import numpy as np

from gaframe.config import RunConfig
from gaframe.contract import Checked, check_fitness, check_genomes, raised
from gaframe.errors import GaframeError, PluginError, extended
from gaframe.evaluation import Problem, Task, default_evaluator
from gaframe.protocols import EngineSetup
from gaframe.registry import Registry, check_options, deprecated, get_registry, say_once
from gaframe.store import RunDirectory, default_run_path, file_error, json_default, replacing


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


def mean_std(values: np.ndarray) -> tuple[float, float]:
    """``(values.mean(), values.std())`` of a 1-d float64 array, the same numbers as numpy's (the same
    sums, in the same order), at a quarter of the calls' overhead."""
    count = values.shape[0]
    mean = float(np.add.reduce(values)) / count
    deviations = values - mean
    np.multiply(deviations, deviations, out=deviations)
    return mean, math.sqrt(float(np.add.reduce(deviations)) / count)  # both IEEE: the same bits as np.sqrt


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


class RunView:
    """What an observer hook sees of a run: read-only.

    ``config`` (the resolved, frozen ``RunConfig``), ``directory`` (with ``.path``),
    ``path``, ``layout``, ``generation``, ``best_fitness``, ``history`` (a tuple of
    rows) and ``evaluation_path``. It cannot change the run.
    """

    __slots__ = ("_run",)

    def __init__(self, run: Run) -> None:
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
    def path(self) -> Path | None:
        return self._run.directory.path if self._run.directory is not None else None

    @property
    def directory(self) -> Any:
        return _DirectoryView(self.path)

    @property
    def task(self) -> Task:
        """Deprecated (0.1): the live task. Read ``config``, ``layout`` and ``evaluation_path`` instead."""
        caller = sys._getframe(1).f_globals.get("__name__", "an observer")
        deprecated(f"{caller}: run.task in an observer hook is deprecated since gaframe 0.2; read run.config, "
                   f"run.layout, run.path and run.evaluation_path of the read-only view instead")
        return self._run.task


@dataclass(frozen=True)
class _DirectoryView:
    path: Path | None


def generation_seed(seed: int, generation: int) -> int:
    """The seed a generation's evaluations derive their episode seeds from (common random numbers):
    ``SeedSequence([seed, 1, generation]).generate_state(1)[0]``, worked out for 256 generations at a
    time (a SeedSequence costs tens of microseconds, a generation's bookkeeping should not)."""
    if 0 <= generation < 2**32 and seed >= 0:
        return _generation_seeds(seed, generation >> 8)[generation & 255]
    return int(np.random.SeedSequence([seed, 1, generation]).generate_state(1, np.uint32)[0])


@functools.lru_cache(maxsize=64)
def _generation_seeds(seed: int, block: int) -> tuple[int, ...]:
    return tuple(seed_sequence_states([*_uint32_words(seed), 1], np.arange(block << 8, (block + 1) << 8)).tolist())


def _uint32_words(value: int) -> list[int]:
    """A non-negative int as SeedSequence takes it: its 32-bit words, lowest first (0: one word)."""
    words = [value & 0xFFFFFFFF]
    value >>= 32
    while value:
        words.append(value & 0xFFFFFFFF)
        value >>= 32
    return words


def seed_sequence_states(words: list[int], last: np.ndarray) -> np.ndarray:
    """``SeedSequence(entropy).generate_state(1, np.uint32)[0]`` for each entry of ``last`` (values below
    2**32), the entropy being ``words`` (32-bit words) followed by that entry: numpy's algorithm
    (``numpy.random.bit_generator``, pool size 4) on whole arrays."""
    mask = np.uint64(0xFFFFFFFF)
    constant = [0x43B0D7E5]  # INIT_A, multiplied by MULT_A at each hashmix

    def hashmix(value: Any) -> Any:
        value = np.bitwise_xor(value, np.uint64(constant[0]))
        constant[0] = constant[0] * 0x931E8875 & 0xFFFFFFFF
        value = value * np.uint64(constant[0]) & mask
        return value ^ (value >> np.uint64(16))

    def mix(x: Any, y: Any) -> Any:
        result = (np.uint64(0xCA01F9DD) * x - np.uint64(0x4973F715) * y) & mask
        return result ^ (result >> np.uint64(16))

    # arrays throughout (one entry for a fixed word): numpy wraps array arithmetic silently, scalars warn
    entropy = [np.full(1, w, np.uint64) for w in words] + [np.asarray(last, dtype=np.uint64)]
    pool = [hashmix(entropy[i] if i < len(entropy) else np.zeros(1, np.uint64)) for i in range(4)]
    for src in range(4):
        for dst in range(4):
            if src != dst:
                pool[dst] = mix(pool[dst], hashmix(pool[src]))
    for src in range(4, len(entropy)):
        for dst in range(4):
            pool[dst] = mix(pool[dst], hashmix(entropy[src]))
    constant_b = 0x8B51F9DD * 0x58F38DED & 0xFFFFFFFF  # INIT_B times MULT_B
    value = (pool[0] ^ np.uint64(0x8B51F9DD)) * np.uint64(constant_b) & mask
    value = value ^ (value >> np.uint64(16))
    return np.broadcast_to(value, np.shape(last)).astype(np.uint32)


def validation_seed(seed: int, index: int) -> int:
    """Held-out seeds for re-scoring the elitist: a stream training never draws from."""
    return int(np.random.SeedSequence([seed, 2, index]).generate_state(1, np.uint32)[0])


def engine_rng(seed: int, round: int = 1) -> np.random.Generator:
    """The engine's generator: ``[seed, 0]`` in the first round, ``[seed, 3, round]`` in a later one."""
    entropy = [seed, 0] if round == 1 else [seed, 3, round]
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence(entropy)))


def load_elitist_bits(path: str | Path) -> np.ndarray:
    """The elitist genome of a finished run directory."""
    data = RunDirectory.open(path).read_json("elitist.json")
    bits = data.get("bits", "")
    if not bits or set(bits) - {"0", "1"}:
        raise GaframeError(f"{path}: elitist.json holds no bit string")
    return np.frombuffer(bits.encode(), dtype=np.uint8) - ord("0")


class Found(NamedTuple):
    """What :meth:`FitnessCache.lookup` found of a generation's genomes."""

    fresh: np.ndarray | range | None  # the genomes to evaluate, first occurrences in order; None: all of them
    hits: list[int]  # genomes found in the cache (all distinct) ...
    rows: list[int]  # ... at these rows of it
    source: np.ndarray | None  # with repeats: per genome a cache row >= 0, or -1 - k for the k-th fresh one
    distinct: np.ndarray | None  # with repeats: the first occurrence of each distinct genome
    sampled: list[int] | None  # the genomes' sampled hashes, where they tell every genome apart ...
    sampled_set: set[int] | None  # ... and their set


class FitnessCache:
    """One generation's fitness by genome, for a deterministic game, held as plain arrays.

    ``rows`` are the genomes ((U, L) uint8 bits, distinct, in the order they first appeared;
    never changed afterwards, so a checkpoint can keep them as they are), ``values`` their
    fitness. A genome is looked up in two steps, both exact:

    - sampled: a 64-bit hash of 32 of the genome's 8-byte words (256 of its bits, one a byte:
      the first 128 and the last 128, which one-point crossover takes from different parents;
      two runs read cold after the engine's breeding take about a quarter less than the eight
      short runs of before). Where these tell every genome of the generation
      apart, and every cached one, a genome whose sampled hash no cached row has is not
      cached, and one whose hash a row has is cached exactly if it equals that row (compared);
    - otherwise (repeated genomes, genomes alike on the sample, tables under 512 bits or not
      whole words): a hash of all the packed bits, every hit compared row for row, the
      repeats resolved one at a time, and a true collision of full hashes falls back to exact
      ``bytes`` keys for that generation.
    """

    _MULTIPLIERS = np.random.Generator(np.random.PCG64(20261213)).integers(
        1, 2**63, size=1 << 14, dtype=np.uint64) * np.uint64(2) + np.uint64(1)
    SAMPLED_WORDS = 32

    def __init__(self, rows: np.ndarray | None = None, values: np.ndarray | None = None,
                 sampled: list[int] | None = None, sampled_set: set[int] | None = None) -> None:
        """``sampled`` (and ``sampled_set``, its set): the rows' sampled hashes, where the caller has them."""
        self.rows = np.zeros((0, 0), np.uint8) if rows is None else np.ascontiguousarray(rows, dtype=np.uint8)
        self.values = np.zeros(0, np.float64) if values is None else np.asarray(values, dtype=np.float64)
        if sampled is None and len(self.rows):
            hashed = self.sampled_hashes(self.rows)
            sampled = hashed.tolist() if hashed is not None else None
        self._sampled: tuple[list[int], set[int]] | None = None
        if sampled is not None:
            keyset = set(sampled) if sampled_set is None else sampled_set
            if len(keyset) == len(self.rows):  # else two cached genomes alike on the sample
                self._sampled = (sampled, keyset)
        self._full: dict[int, int] | None = None  # the full hashes' index, made when first needed

    @classmethod
    def kept(cls, rows: np.ndarray, values: np.ndarray, sampled: list[int], sampled_set: set[int]) -> FitnessCache:
        """The cache of a generation whose genomes' sampled hashes told them all apart: ``rows`` (uint8,
        C-contiguous) and ``values`` (float64) as they are, without the constructor's conversions."""
        cache = object.__new__(cls)
        cache.rows, cache.values, cache._sampled, cache._full = rows, values, (sampled, sampled_set), None
        return cache

    @classmethod
    def from_packed(cls, packed: np.ndarray, values: np.ndarray, length: int) -> FitnessCache:
        """The cache a checkpoint holds (packed rows) for genomes of ``length`` bits."""
        packed = np.asarray(packed, dtype=np.uint8)
        if packed.ndim != 2 or packed.shape[1] != (length + 7) // 8 or len(packed) != len(values):
            return cls()
        return cls(np.unpackbits(packed, axis=1, count=length), values)

    def packed(self) -> np.ndarray:
        """The rows' bits packed, as a checkpoint keeps them."""
        return np.packbits(self.rows, axis=1)

    @classmethod
    def hashes(cls, packed: np.ndarray) -> np.ndarray:
        width = packed.shape[1]
        if width % 8:
            packed = np.concatenate([packed, np.zeros((len(packed), 8 - width % 8), np.uint8)], axis=1)
        words = np.ascontiguousarray(packed).view(np.uint64)
        multipliers = cls._MULTIPLIERS
        if words.shape[1] > len(multipliers):
            multipliers = np.resize(multipliers, words.shape[1])
        return np.dot(words, multipliers[:words.shape[1]])  # the products' sum modulo 2**64

    @classmethod
    def sampled_hashes(cls, genomes: np.ndarray) -> np.ndarray | None:
        """A hash of SAMPLED_WORDS 8-byte words of each genome, half at each end; None where the
        genomes are short (under 512 bits, where the full hash is as cheap) or not whole words."""
        length = genomes.shape[1]
        if length < 512 or length % 8 or not genomes.flags.c_contiguous:
            return None
        words, half = genomes.view(np.uint64), cls.SAMPLED_WORDS // 2
        sample = np.concatenate((words[:, :half], words[:, length // 8 - half:]), axis=1)  # two slices, no gather
        return sample @ cls._MULTIPLIERS[:cls.SAMPLED_WORDS]

    def lookup(self, genomes: np.ndarray) -> Found | None:
        """Which of this generation's genomes are cached, which to evaluate; None on a full-hash
        collision."""
        same = self.rows.shape[1:] == genomes.shape[1:]
        count = len(genomes)
        hashed = self.sampled_hashes(genomes)
        if hashed is not None and (self._sampled is not None or not same or not len(self.rows)):
            keys = hashed.tolist()
            distinct = set(keys)
            if len(distinct) == count:  # the sample tells them apart: exact by the sample
                known, known_set = self._sampled if same and self._sampled is not None else ([], set())
                common = known_set & distinct
                if len(common) <= 8:
                    hits = sorted((keys.index(k), known.index(k)) for k in common)
                else:
                    here, there = dict(zip(keys, range(count))), dict(zip(known, range(len(known))))
                    hits = sorted((here[k], there[k]) for k in common)
                if len(hits) > 8:
                    index, rows = [i for i, _ in hits], [j for _, j in hits]
                    equal = (self.rows[rows] == genomes[index]).all(axis=1).tolist()
                else:
                    equal = [self.rows[j].tobytes() == genomes[i].tobytes() for i, j in hits]
                hits = [h for h, e in zip(hits, equal) if e]  # alike on the sample only: fresh
                return self._found(hits, count, keys, distinct)
        return self._lookup_full(np.packbits(genomes, axis=1), same)

    @staticmethod
    def _found(hits: list[tuple[int, int]], count: int, sampled: list[int] | None = None,
               sampled_set: set[int] | None = None) -> Found:
        if not hits:
            return Found(None, [], [], None, None, sampled, sampled_set)
        index, rows = [i for i, _ in hits], [j for _, j in hits]
        if index[-1] == len(index) - 1:  # the first ones (the elitists): the rest in one piece
            fresh = range(len(index), count)  # (a range: indexed like the array, without making one)
        else:
            mask = np.ones(count, bool)
            mask[index] = False
            fresh = np.flatnonzero(mask)
        return Found(fresh, index, rows, None, None, sampled, sampled_set)

    def _lookup_full(self, packed: np.ndarray, same: bool) -> Found | None:
        if not same:
            known: dict[int, int] = {}
        else:
            if self._full is None:
                self._full = dict(zip(self.hashes(self.packed()).tolist(), range(len(self.rows))))
            known = self._full
        keys = self.hashes(packed).tolist()
        count = len(keys)
        distinct = set(keys)
        if len(distinct) < count:  # the same genome twice (or a collision): one at a time
            return self._lookup_repeats(packed, keys, known)
        common = known.keys() & distinct
        hits = sorted((keys.index(k), known[k]) for k in common)
        if hits and not np.array_equal(self.packed()[[j for _, j in hits]], packed[[i for i, _ in hits]]):
            return None
        return self._found(hits, count)

    def _lookup_repeats(self, packed: np.ndarray, keys: list[int], known: dict[int, int]) -> Found | None:
        source = np.empty(len(packed), np.int64)
        fresh: dict[int, int] = {}
        fresh_index: list[int] = []
        first: dict[int, int] = {}
        for i, h in enumerate(keys):
            if h not in first:
                first[h] = i
            j = known.get(h)
            if j is None:
                j = fresh.get(h)
                if j is None:
                    j = fresh[h] = len(fresh_index)
                    fresh_index.append(i)
                j = -1 - j
            source[i] = j
        cached = source >= 0
        reference = np.empty_like(packed)
        if cached.any():
            reference[cached] = self.packed()[source[cached]]
        if not cached.all():
            reference[~cached] = packed[np.asarray(fresh_index, np.int64)[-1 - source[~cached]]]
        if not np.array_equal(reference, packed):
            return None
        return Found(np.asarray(fresh_index, np.int64), [], [], source, np.asarray(list(first.values()), np.int64),
                     None, None)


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


class Run:
    """A fully resolved, validated run. Nothing is written until :meth:`execute`."""

    def __init__(
        self,
        config: RunConfig,
        out: str | Path | None = None,
        *,
        registry: Registry | None = None,
        seed_from: str | Path | None = None,
        progress: Callable[[GenerationStats], None] | None = None,
        on_generation: Callable[[GenerationStats], Any] | None = None,
        write: bool = True,
        _directory: RunDirectory | None = None,
    ) -> None:
        """``write=False`` keeps the run in memory: no directory, no checkpoint, no files
        until :meth:`save`. ``on_generation(stats)`` is called after each generation and
        stops the run by returning True."""
        self.registry = registry or get_registry()
        reg = self.registry
        cfg = config.resolved(reg)
        for kind in ("engine", "selection", "crossover", "mutation", "evaluator"):
            if getattr(cfg, kind) is not None:
                reg.get(kind, getattr(cfg, kind))
        check_pairing(cfg, reg)
        self.problem = Problem.of(cfg, reg)
        self.task: Task = self.problem.task()  # the serial evaluator plays this one too
        if cfg.episodes > 1 and self.task.deterministic:
            say_once(f"{reg.label('environment', cfg.env)} is deterministic: its {cfg.episodes} episodes per "
                     f"scenario are the same episode, played {cfg.episodes} times; use --episodes 1")
        for kind in ("perception", "codec", "fitness"):  # what a component worked out goes into config.toml
            record = getattr(getattr(self.task, kind), "recorded_options", None)
            extra = {k: v for k, v in (record() if record else {}).items() if k not in cfg.options.get(kind, {})}
            if extra:
                cfg = cfg.with_options({kind: extra})
        if cfg.evaluator is None:  # the fastest here for this task: serial where the batch path plays
            cfg = cfg.replace(evaluator=default_evaluator(self.task, cfg.population))
        self.config = cfg
        self.layout = self.task.layout
        self.layout.check_population_fits(cfg.population)
        self.deterministic = self.task.deterministic
        held_out = self.problem.held_out(reg)  # built now: a bad test= is refused before anything runs
        try:
            self.test_task: Task | None = held_out.build(reg) if held_out is not None else None
        except GaframeError as exc:
            if isinstance(exc, PluginError):
                raise
            raise GaframeError(f"test=: {exc}") from None
        if self.test_task is not None and self.test_task.layout != self.layout:
            raise GaframeError(f"test= scenarios need a table of {self.test_task.layout.genome_length} bits, "
                               f"training's has {self.layout.genome_length}: hold out scenarios of the same game")
        opts = cfg.options
        checked = {kind: Checked(reg.create(kind, getattr(cfg, kind), opts.get(kind)), kind,
                                 reg.label(kind, getattr(cfg, kind)))
                   for kind in ("selection", "crossover", "mutation")}
        self.mutation = checked["mutation"]
        rng = engine_rng(cfg.seed)
        initial = None
        if seed_from is not None:
            initial = self._seeded_population(load_elitist_bits(seed_from), rng, str(seed_from))
        setup = EngineSetup(layout=self.layout, population=cfg.population, selection=checked["selection"],
                            crossover=checked["crossover"], mutation=self.mutation,
                            crossover_rate=cfg.crossover_rate, mutation_rate=cfg.mutation_rate,
                            elitism=cfg.elitism, rng=rng, initial=initial)
        self._setup = setup
        self.engine = create_engine(reg, cfg.engine, opts.get("engine"), setup)
        self._fresh_populations = trusted_engine(self.engine)  # (decided where the run makes its engine)
        self.engine_label = reg.label("engine", cfg.engine)
        self._scanned: Any = None  # the engine whose population was last checked bit for bit
        evaluator_factory = reg.spec("evaluator", cfg.evaluator).load()
        check_options(evaluator_factory, opts.get("evaluator", {}), f"evaluator {cfg.evaluator!r}",
                      reserved={"problem"})
        self.seed_from = str(seed_from) if seed_from is not None else None
        self.progress = progress
        self.on_generation = on_generation
        self.write = write
        self.result: RunResult | None = None
        self.elitist: dict[str, Any] | None = None
        self.episodes: list[Any] = []
        self._out = Path(out) if out is not None else None
        if self._out is not None:
            RunDirectory.check_new(self._out)
        self.directory = _directory
        self.history: list[dict[str, Any]] = []
        self.best_genome: np.ndarray | None = None
        self.best_fitness = -1.0
        self.best_seed = 0  # the episode seed the elitist earned its fitness with
        self.generation_solved: int | None = None
        # iterated learning: the round being played (1-based), the run's generation it began at,
        # the generation the best last improved at (for --stagnation), and where each round began
        self.round = 1
        self.round_start = 0
        self.improved_at = 0
        self.round_starts: list[int] = [0]
        self.evaluations = 0
        self.elapsed = 0.0
        self._cache = FitnessCache()
        self._checkpointed: int | None = None  # the generation of the last checkpoint written
        self._unsaved: tuple | None = None  # the last generation's state (_checkpoint), not yet written
        self._saved_at = time.monotonic()
        self._config_pending = False
        self.view = RunView(self)

    def _seeded_population(self, elitist: np.ndarray, rng: np.random.Generator, where: str) -> np.ndarray:
        """Iterated learning: the elitist, half the population its mutants, the rest random."""
        if elitist.shape[0] != self.layout.genome_length:
            raise GaframeError(
                f"{where}: its elitist has {elitist.shape[0]} bits, this run's table needs "
                f"{self.layout.genome_length} (n={self.layout.n}, k={self.layout.k}, m={self.layout.m})"
            )
        size = self.config.population
        population = self.layout.random(size, rng)
        mutants = size // 2
        population[:mutants] = self.mutation(
            np.repeat(elitist[None, :], mutants, axis=0), self.config.mutation_rate, rng, self.layout
        )
        population[0] = elitist
        return population

    # -- rounds (iterated learning) ---------------------------------------------------------
    @property
    def generation(self) -> int:
        """Generations the run has played, over all its rounds (the engine counts its round's only)."""
        return self.round_start + self.engine.generation

    @property
    def round_over(self) -> bool:
        """The round has played ``generations`` generations, or the best has not improved for
        ``stagnation`` generations of it."""
        cfg = self.config
        return (self.engine.generation >= cfg.generations
                or (cfg.stagnation is not None and self.generation - self.improved_at >= cfg.stagnation))

    @property
    def exhausted(self) -> bool:
        """No generation is left to play: the last round is over."""
        return self.round >= self.config.rounds and self.round_over

    def _next_round(self) -> None:
        """Start the next round from the elitist, as ``--from`` starts a run from another run's:
        a new population holding the elitist (the best of all rounds so far), mutants of it (at the
        run's mutation rate) up to half the population and random tables for the rest, bred by a new
        engine with its own generator (``SeedSequence([seed, 3, round])``); generations go on counting."""
        assert self.best_genome is not None
        self.round += 1
        self.round_start = self.improved_at = self.generation
        self.round_starts.append(self.round_start)
        rng = engine_rng(self.config.seed, self.round)  # type: ignore[arg-type]
        initial = self._seeded_population(self.best_genome, rng, f"round {self.round}")
        setup = dataclasses.replace(self._setup, rng=rng, initial=initial)
        self.engine = create_engine(self.registry, self.config.engine, self.config.options.get("engine"), setup)
        self._fresh_populations = trusted_engine(self.engine)

    # -- the loop ---------------------------------------------------------------------------
    def _evaluate(self, evaluator: Any, genomes: np.ndarray, generation: int) -> np.ndarray:
        seed = generation_seed(self.config.seed, generation)  # type: ignore[arg-type]
        if not self.deterministic:
            self.evaluations += len(genomes)
            return self._checked_fitness(self._evaluated(evaluator, genomes, seed, generation, None), len(genomes))
        found = self._cache.lookup(genomes)
        if found is None:  # two genomes' full hashes collided: exact keys this once
            return self._evaluate_by_bytes(evaluator, genomes, seed, generation)
        count = len(genomes) if found.fresh is None else len(found.fresh)
        if count:
            index = found.fresh
            if index is None:
                part = genomes
            else:  # the fresh genomes in one piece where they are one (the elitist first, the rest fresh)
                first, last = int(index[0]), int(index[-1])
                piece = last - first + 1 == count
                part = genomes[first:last + 1] if piece else genomes[index]
            values = self._checked_fitness(self._evaluated(evaluator, part, seed, generation, index), count)
            self.evaluations += count
        source = found.source
        if found.fresh is None:  # all fresh and distinct: in their order
            fitness = values
        elif source is None:  # all distinct, some cached
            fitness = np.empty(len(genomes), np.float64)
            if count and piece:
                fitness[first:last + 1] = values
            elif count:
                fitness[found.fresh] = values
            cached_values = self._cache.values
            if len(found.hits) > 8:
                fitness[found.hits] = cached_values[found.rows]
            else:
                for i, j in zip(found.hits, found.rows):  # a few (the elitists)
                    fitness[i] = cached_values[j]
        else:  # repeats
            cached = source >= 0
            fitness = np.empty(len(genomes), np.float64)
            fitness[cached] = self._cache.values[source[cached]]
            if count:
                fitness[~cached] = values[-1 - source[~cached]]
        # keep one generation: bounded memory. The rows as they are where the engine hands out a new array
        # each generation and never changes it, else copied; the values copied (an engine may change them)
        if found.distinct is None:
            rows = genomes if self._fresh_populations else genomes.copy()
            if found.sampled is not None:  # checked genomes, all told apart by the sample
                self._cache = FitnessCache.kept(rows, fitness.copy(), found.sampled, found.sampled_set)
            else:
                self._cache = FitnessCache(rows, fitness.copy())
        else:
            self._cache = FitnessCache(genomes[found.distinct], fitness[found.distinct])
        return fitness

    def _evaluate_by_bytes(self, evaluator: Any, genomes: np.ndarray, seed: int, generation: int) -> np.ndarray:
        """The fitness cache with exact bytes keys: where two genomes' hashes collide."""
        cache = {row.tobytes(): float(v) for row, v in zip(self._cache.rows, self._cache.values)}
        keys = [row.tobytes() for row in genomes]
        fresh: dict[bytes, int] = {}
        for i, key in enumerate(keys):
            if key not in cache and key not in fresh:
                fresh[key] = i
        if fresh:
            index = list(fresh.values())
            values = self._checked_fitness(self._evaluated(evaluator, genomes[index], seed, generation, index),
                                           len(fresh))
            cache.update(zip(fresh.keys(), values.tolist()))
            self.evaluations += len(fresh)
        fitness = np.array([cache[k] for k in keys], dtype=np.float64)
        first: dict[bytes, int] = {}
        for i, key in enumerate(keys):
            first.setdefault(key, i)
        distinct = list(first.values())
        self._cache = FitnessCache(genomes[distinct], fitness[distinct])
        return fitness

    @staticmethod
    def _evaluated(evaluator: Any, genomes: np.ndarray, seed: int, generation: int,
                   index: Any) -> Any:
        """The evaluator's values; an error says which genome of the population, in which generation."""
        try:
            return evaluator.evaluate(genomes, seed)
        except PluginError as exc:
            where: dict[str, Any] = {"generation": generation + 1}  # as history.csv counts them
            genome = exc.where.pop("genome", None)
            if genome is not None:
                where["genome"] = int(index[genome]) if index is not None and 0 <= genome < len(index) else genome
            raise exc.at(**where) from exc.__cause__

    def _checked_fitness(self, values: Any, count: int) -> np.ndarray:
        try:
            return check_fitness(values, count)
        except PluginError as exc:
            message = exc.message.removeprefix("must return ").replace("per episode", "per genome")
            raise PluginError("evaluator", f"evaluate() must return {message}",
                              self.registry.label("evaluator", self.config.evaluator)) from None

    def _ask(self) -> np.ndarray:
        try:
            genomes = self.engine.ask()
        except GaframeError:
            raise
        except Exception as exc:  # noqa: BLE001
            raise raised("engine", exc, " in ask()").named(self.engine_label) from exc
        # every bit of the first population an engine hands out (new, seeded, restored); later ones of an
        # engine that breeds only from checked operators' outputs: their shape and dtype
        bits = not self._fresh_populations or self._scanned is not self.engine
        try:
            checked = check_genomes(genomes, self.config.population, self.layout.genome_length, bits)
        except PluginError as exc:
            raise exc.named(self.engine_label) from None
        self._scanned = self.engine
        return checked

    def _tell(self, fitness: np.ndarray) -> None:
        before = self.engine.generation
        try:
            self.engine.tell(fitness)
        except GaframeError:
            raise
        except Exception as exc:  # noqa: BLE001
            raise raised("engine", exc, " in tell()").named(self.engine_label) from exc
        if self.engine.generation != before + 1:
            raise PluginError("engine", f"tell() must advance generation by one: it was {before}, it is "
                                        f"{self.engine.generation!r}", self.engine_label)

    def _observe(self, hook: Any, name: str, **kwargs: Any) -> list[Any]:
        """Call an observer hook; an observer's exception is reported as that observer's, in one line."""
        try:
            return getattr(hook, name)(run=self.view, **kwargs)
        except GaframeError:
            raise
        except Exception as exc:  # noqa: BLE001
            raise raised("observer", exc, f" in {name}").named(f"an observer ({name})") from exc

    def execute(self) -> RunResult:
        cfg = self.config
        # the evaluator first: a cluster that cannot be reached must leave nothing behind
        evaluator = self.registry.create(
            "evaluator", cfg.evaluator, cfg.options.get("evaluator"), problem=self.problem
        )
        hook = self.registry.hook()
        stopped = False
        created = self.directory is None
        looped = False
        try:
            if self.directory is None and self.write:
                self.directory = RunDirectory.create(self._out or default_run_path(cfg.env.rpartition(":")[2]),
                                                     cfg.to_toml())
                self.directory.lock()
            elif self.directory is not None:
                self.directory.lock()
            self._observe(hook, "gaframe_run_started")
            observed = hook.gaframe_generation_done
            total = cfg.generations * cfg.rounds
            start = time.perf_counter() - self.elapsed
            while self.generation_solved is None and not stopped:
                if self.round_over:
                    if self.round >= cfg.rounds:
                        break
                    self._next_round()
                population = self._ask()
                fitness = self._evaluate(evaluator, population, self.generation)
                # the generation's statistics before the engine is told (it may change the values in place),
                # and while they are in the cache
                best = int(fitness.argmax())  # the method: numpy's function adds two Python calls
                top = float(fitness[best])
                mean, std = mean_std(fitness)
                improved = top > self.best_fitness
                if improved:
                    self.best_fitness = top
                    self.best_genome = population[best].copy()
                    self.best_seed = generation_seed(cfg.seed, self.generation)  # type: ignore[arg-type]
                self._tell(fitness)
                generation = self.generation
                if improved:
                    self.improved_at = generation
                self.elapsed = time.perf_counter() - start
                if self.best_fitness >= cfg.target:
                    self.generation_solved = generation
                row = {"generation": generation, "best": top, "mean": mean, "std": std,
                       "evaluations": self.evaluations, "seconds": round(self.elapsed, 4), "round": self.round}
                stats = GenerationStats.of(row, total, checked=True)
                self.history.append(row)
                if self.directory is not None:
                    self._checkpoint(at_most_every=CHECKPOINT_SECONDS)
                if self.progress:
                    self.progress(stats)
                if observed.get_hookimpls():  # no observer installed: no hook call a generation
                    stopped = any(bool(r) for r in self._observe(hook, "gaframe_generation_done", stats=stats))
                if self.on_generation is not None and self.on_generation(stats):
                    stopped = True
            # every stop: the last generation's state, written while the elitist is replayed and drawn
            if self._unsaved is None and self.directory is not None and self.history:
                # nothing played here (a resume of a run killed during its final writes): history.csv
                # may lag its checkpoint's, whose history this run holds: write it before the final files
                self._join_writer()
                self.directory.write_history(self.history)
            self._flush_checkpoint(background=True)
            looped = True
        except PluginError as exc:
            self._flush_checkpoint(quiet=True)  # the last finished generation's, before saying which
            raise self._failed(exc, created) from exc.__cause__
        except OSError as exc:  # a full disk, a folder made read-only under the run
            raise self._failed(file_error(exc), created) from None
        finally:
            if not looped:
                self._flush_checkpoint(quiet=True)  # Ctrl-C, SIGTERM, any error: the last finished generation's
            evaluator.close()
            if not looped and self.directory is not None:  # failed or interrupted: let the next writer in
                self.directory.unlock()
        try:
            result = self._finish()
            self._join_writer()  # the last checkpoint is on disk before the run is done
        except PluginError as exc:  # replaying the elitist for the files: the checkpoint stands
            self._join_writer(quiet=True)
            raise self._failed(exc, created) from exc.__cause__
        except OSError as exc:
            raise self._failed(file_error(exc), created) from None
        finally:
            self._join_writer(quiet=True)
            if self.directory is not None:
                self.directory.unlock()
        try:
            self._observe(hook, "gaframe_run_finished", result=result)
        except PluginError as exc:  # the files are written: say so
            raise exc.named("", f"; the run's files in {self.directory.path if self.directory else '(memory)'} "
                                f"are complete") from exc.__cause__
        return result

    def _failed(self, exc: GaframeError, created: bool) -> GaframeError:
        """A component broke the contract, or a file could not be written, mid-run: leave nothing, or an
        intact checkpoint and the way on."""
        fix = "fix the plugin" if isinstance(exc, PluginError) else "fix that"
        tail = ""
        if self.directory is not None and self._checkpointed is None and created:
            shutil.rmtree(self.directory.path, ignore_errors=True)
            self.directory = None
            tail = "; no run directory was kept"
        elif self.directory is not None and self._checkpointed is None:
            tail = (f"; {self.directory.path} holds no checkpoint yet: {fix}, then gaframe resume "
                    f"{self.directory.path} starts it afresh")
        elif self.directory is not None:
            tail = (f"; the checkpoint of generation {self._checkpointed} in {self.directory.path} is intact: "
                    f"{fix}, then: gaframe resume {self.directory.path}")
        return extended(exc, tail)

    # -- files ------------------------------------------------------------------------------
    def _checkpoint(self, at_most_every: float | None = None) -> None:
        """Everything needed to continue exactly, in one atomic file; history.csv is derived from it.

        The fitness cache goes in too, so a resumed run plays (and counts) exactly the
        episodes the uncut run would have. With ``at_most_every`` (seconds) the state is taken
        now and written only if that long has passed since the last write; the run writes what
        is left at every stop, error and signal (:meth:`_flush_checkpoint`), so a resume
        continues from the last finished generation, or after a kill from at most that long
        before it. Taking the state is cheap: the engine's state (its arrays copied only where
        the engine may change them in place) and references to values never changed
        afterwards; the checkpoint's contents are put together only when it is written.
        """
        assert self.directory is not None and self.best_genome is not None
        try:
            state = dict(self.engine.state())
        except GaframeError:
            raise
        except Exception as exc:  # noqa: BLE001
            raise raised("engine", exc, " in state()").named(self.engine_label) from exc
        if not self._fresh_populations:  # arrays the engine may change in place: copied now where they may
            state = {k: self._kept(k, v) if isinstance(v, np.ndarray) else v for k, v in state.items()}
        if self._unsaved is None and self._checkpointed is None:
            self._split_state(state)  # the first generation's: a state the file cannot hold fails at once
        # a trusted engine's arrays are new each generation: kept as they are, split from the plain values
        # only when written (the once-a-second write, or a stop), not every generation
        self._unsaved = (state, self.best_genome, self._cache,
                         (self.best_fitness, self.best_seed, self.generation_solved, self.evaluations,
                          self.elapsed, self.round, self.round_start, self.improved_at, tuple(self.round_starts)),
                         len(self.history))
        if at_most_every is None:
            self._flush_checkpoint()
        elif time.monotonic() - self._saved_at >= at_most_every and not self._writing():
            self._flush_checkpoint(background=True)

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
                         ).named(self.engine_label) from exc
        return arrays, plain

    def _contents(self, taken: tuple) -> tuple[dict[str, np.ndarray], dict[str, Any], int]:
        """The checkpoint's arrays and metadata from the state :meth:`_checkpoint` took."""
        state, best_genome, cache, scalars, rows = taken
        engine_arrays, plain = self._split_state(state)
        best_fitness, best_seed, solved, evaluations, elapsed, round_, start, improved_at, starts = scalars
        arrays = {f"engine.{k}": v for k, v in engine_arrays.items()}
        arrays["best_genome"] = best_genome
        arrays["cache_keys"] = cache.packed()
        arrays["cache_values"] = cache.values
        meta = {
            "engine": plain,
            "best_fitness": best_fitness,
            "best_seed": best_seed,
            "generation_solved": solved,
            "evaluations": evaluations,
            "elapsed": elapsed,
            "seed_from": self.seed_from,
            "rounds": {"round": round_, "start": start, "improved_at": improved_at, "starts": list(starts)},
            "history": self.history,
            "format": CHECKPOINT_FORMAT,
            "config": self._played_config(),
        }
        return arrays, meta, rows

    def _kept(self, key: str, array: np.ndarray) -> np.ndarray:
        """An engine's state array as the checkpoint keeps it until written: a copy where the engine
        might change it in place (the first time, and whenever it hands back memory it handed back
        the generation before), else the array itself (the GA's is new every generation)."""
        seen = getattr(self, "_engine_arrays", {})
        last = seen.get(key)
        seen[key] = array
        self._engine_arrays = seen
        return array.copy() if last is None or np.may_share_memory(array, last) else array

    def _played_config(self) -> dict[str, Any]:
        """``played_config(self.config)``, worked out once per configuration (it is JSON round-tripped)."""
        if getattr(self, "_played", (None,))[0] is not self.config:
            self._played = (self.config, played_config(self.config))
        return self._played[1]

    def _flush_checkpoint(self, quiet: bool = False, background: bool = False) -> None:
        """Write the state :meth:`_checkpoint` took, if it is not written yet, after the write in flight.

        ``background``: in a thread of its own (the once-a-second writes, whose fsyncs would
        otherwise stall the loop; the state it writes is never changed afterwards), its error
        raised by the next flush. ``quiet``: on the way out of an error or a signal, where a
        failed write must not hide what stopped the run.
        """
        try:
            self._join_writer()
        except Exception:  # noqa: BLE001
            if not quiet:
                raise
        if self._unsaved is None or self.directory is None:
            return
        try:
            arrays, meta, rows = self._contents(self._unsaved)
        except Exception:  # noqa: BLE001
            if not quiet:
                raise
            return
        history = self.history[:rows]
        self._unsaved = None
        self._saved_at = time.monotonic()
        if background:
            self._writer = BackgroundWrite(self._write_checkpoint, arrays, meta, history)
            self._writer.start()
            return
        try:
            self._write_checkpoint(arrays, meta, history)
        except Exception:  # noqa: BLE001
            if quiet:
                return
            raise

    def _write_checkpoint(self, arrays: dict[str, np.ndarray], meta: dict[str, Any], history: list) -> None:
        assert self.directory is not None
        # one fsync of the folder for both names (FSYNC-ONCE): each file's data is fsynced on its own
        self.directory.write_checkpoint(arrays, {**meta, "history": history}, folder=False)
        self.directory.write_history(history, folder=False)
        self.directory.sync()
        self._checkpointed = history[-1]["generation"]
        if self._config_pending:  # a resume's new generation limit, recorded once it has played on
            self.directory.write_text("config.toml", self.config.to_toml())
            self._config_pending = False

    def _writing(self) -> bool:
        writer = getattr(self, "_writer", None)
        return writer is not None and not writer.done()

    def _join_writer(self, quiet: bool = False) -> None:
        """Wait for the checkpoint being written in the background; raise its error (not if ``quiet``)."""
        writer = getattr(self, "_writer", None)
        try:
            if writer is not None:
                writer.result()
        except Exception:  # noqa: BLE001
            if not quiet:
                raise
        finally:
            if writer is not None and writer.done():
                self._writer = None

    def versions(self) -> dict[str, str]:
        cfg = self.config
        out: dict[str, str] = {}
        for kind, name in (("environment", cfg.env), ("perception", cfg.perception), ("codec", cfg.codec),
                           ("fitness", cfg.fitness), ("engine", cfg.engine), ("selection", cfg.selection),
                           ("crossover", cfg.crossover), ("mutation", cfg.mutation),
                           ("evaluator", cfg.evaluator)):
            provider = self.registry.provider_of(kind, name)  # type: ignore[arg-type]
            out[provider.distribution] = provider.version
        return dict(sorted(out.items()))

    def _held_out(self) -> dict[str, Any]:
        """The elitist on the held-out scenarios: played once for a deterministic game, else the mean over
        ``validation`` held-out seeds (at least one)."""
        test = self.test_task
        if test is None:
            return {}
        genome = self.best_genome[None, :]
        # played as training plays them (the batch path where the game has one: a held-out score over 100
        # seeds took ~40 s one recorded reference episode at a time), not drawn, so not recorded
        if test.deterministic:
            per = test.scenario_scores(genome, self.best_seed)[:, 0].tolist()  # type: ignore[arg-type]
        else:
            seeds = [validation_seed(self.config.seed, i) for i in range(max(1, self.config.validation))]
            per = np.mean([test.scenario_scores(genome, s)[:, 0] for s in seeds], axis=0).tolist()
        combined = float(np.mean(per) if test.aggregate == "mean" else np.min(per))
        return {"test_fitness": combined, "test_scenario_fitness": [float(v) for v in per],
                "test_scenarios": [test.scenario_name(i) for i in range(test.scenarios)]}

    def _finish(self) -> RunResult:
        """Replay the elitist, re-score it on held-out seeds where that means something, write the files."""
        assert self.best_genome is not None
        episodes = self.task.play(self.best_genome, self.best_seed)
        validation = None
        count = 0 if self.deterministic else self.config.validation
        if count:
            genome = self.best_genome[None, :]
            validation = float(np.mean([self.task.evaluate(genome, validation_seed(self.config.seed, i))[0]
                                        for i in range(count)]))
        self.episodes = episodes
        self.result = RunResult(
            best_fitness=self.best_fitness,
            solved=self.generation_solved is not None,
            generation_solved=self.generation_solved,
            generations=self.generation,
            evaluations=self.evaluations,
            seed=self.config.seed,  # type: ignore[arg-type]
            wall_seconds=round(self.elapsed, 3),
            versions=self.versions(),
            directory=str(self.directory.path) if self.directory is not None else "",
            elitist_seed=self.best_seed,
            scenario_fitness=self.task.scenario_fitness(episodes),
            validation_fitness=validation,
            validation_evaluations=count,
            deterministic=self.deterministic,
            evaluation_path=self.task.path,
            round=self.round,
            round_starts=list(self.round_starts),
            **self._held_out(),
        )
        self.elitist = describe_elitist(self.task, self.best_genome, self.best_fitness, episodes)
        if self.directory is not None:
            self._write_final()
        return self.result

    def _write_final(self) -> None:
        assert self.directory is not None and self.result is not None
        # the first episode of each scenario; result.json goes last: a run with it has all its files
        with replacing(self.directory.path / "trajectory.png", folder=False) as tmp:
            self.task.draw(self.episodes[::self.task.episodes_per_scenario], tmp)
        self.directory.write_json("elitist.json", self.elitist, folder=False)
        self.directory.sync()  # the picture's and the elitist's names at once (FSYNC-ONCE)
        self._join_writer()  # the last checkpoint and history.csv are on disk before result.json
        self.directory.write_json("result.json", asdict(self.result))

    def save(self, path: str | Path) -> RunDirectory:
        """Write the run directory ``gaframe run`` would have written (an in-memory run's, to ``path``)."""
        if self.best_genome is None:
            raise GaframeError("the run has no generation yet: nothing to save")
        self.directory = RunDirectory.create(path, self.config.to_toml())
        self._checkpoint()
        if self.result is not None:
            self.result.directory = str(self.directory.path)
            self._write_final()
        return self.directory

    # -- resume -----------------------------------------------------------------------------
    @classmethod
    def resume(
        cls,
        path: str | Path,
        generations: int | None = None,
        *,
        progress: Callable[[GenerationStats], None] | None = None,
    ) -> Run:
        directory = RunDirectory.open(path)
        if not (directory.path / "checkpoint.npz").exists() and not (directory.path / "history.csv").exists():
            # stopped before its first checkpoint: start afresh from the recorded configuration
            config = RunConfig.from_mapping(RunConfig.load(directory.config_path), where=str(directory.config_path))
            if generations is not None:
                config = config.replace(generations=generations)
            return cls(config, progress=progress, _directory=directory)
        run = cls.load(path, generations, progress=progress)
        config, directory = run.config, run.directory
        if run.exhausted and run.generation_solved is None and run.finished:
            if config.rounds > 1 or config.stagnation is not None:
                last = run.engine.generation
                how = (f"pass --generations N with N > {last} to lengthen the last round" if last >= config.generations
                       else f"its last round stopped after {last} generations without improvement (stagnation "
                            f"{config.stagnation}); start a new run with --from {path} to go on")
                raise GaframeError(f"{path}: the run already played its {run.round} round(s), {run.generation} "
                                   f"generations; {how}")
            raise GaframeError(
                f"{path}: the run already did {run.engine.generation} generations; "
                f"pass --generations N with N > {run.engine.generation} to go on"
            )
        if generations is not None and run.generation_solved is None:
            directory.lock()  # one writer per run directory, from here on
            run._config_pending = True  # config.toml takes the new limit at the first new checkpoint
        return run

    @property
    def finished(self) -> bool:
        """Whether the run's files are all written (a kill after the last checkpoint leaves them to write)."""
        return self.directory is not None and (self.directory.path / "result.json").exists() and \
            (self.directory.path / "elitist.json").exists()

    @classmethod
    def load(
        cls,
        path: str | Path,
        generations: int | None = None,
        *,
        progress: Callable[[GenerationStats], None] | None = None,
        on_generation: Callable[[GenerationStats], Any] | None = None,
    ) -> Run:
        """A run directory's run, in the state of its checkpoint (finished or not); nothing is written."""
        directory = RunDirectory.open(path)
        config = RunConfig.from_mapping(RunConfig.load(directory.config_path), where=str(directory.config_path))
        arrays, meta = directory.read_checkpoint()
        if generations is not None:
            config = config.replace(generations=generations)
        run = cls(config, progress=progress, on_generation=on_generation, _directory=directory)
        engine_state: dict[str, Any] = dict(meta["engine"])
        engine_state.update({k.removeprefix("engine."): v for k, v in arrays.items() if k.startswith("engine.")})
        if "history" not in meta:
            raise GaframeError(f"{path}: the checkpoint was written by an older gaframe and cannot be resumed")
        recorded = meta.get("config")
        if recorded is not None:  # format 2: the checkpoint knows the configuration that made it
            now = played_config(run.config)
            default = played_config(RunConfig(env=run.config.env))  # a key an older gaframe did not record
            for key, value in run.registry.get("environment", run.config.env).spec.former_options.items():
                default.setdefault(f"options.env.{key}", value)  # recorded before the game recorded it
            changed = sorted(k for k in set(now) | set(recorded)
                             if now.get(k) != recorded.get(k, default.get(k)))
            if changed:
                raise GaframeError(f"{directory.config_path}: {', '.join(changed)} changed since the checkpoint was "
                                   f"written; a resume must play what the run played (only generations may "
                                   f"change, with --generations). Start a new run with --config instead")
        run.engine.restore(engine_state)
        run.best_genome = arrays["best_genome"]
        run.best_fitness = float(meta["best_fitness"])
        run.best_seed = int(meta["best_seed"])
        run.generation_solved = meta["generation_solved"]
        run.evaluations = int(meta["evaluations"])
        run.elapsed = float(meta["elapsed"])
        run.seed_from = meta.get("seed_from")
        rounds = meta.get("rounds") or {}  # a checkpoint from before rounds: one round
        run.round = int(rounds.get("round", 1))
        run.round_start = int(rounds.get("start", 0))
        run.improved_at = int(rounds.get("improved_at", 0))
        run.round_starts = [int(g) for g in rounds.get("starts", [0])]
        run.history = list(meta["history"])
        run._cache = FitnessCache.from_packed(arrays["cache_keys"], arrays["cache_values"], run.layout.genome_length)
        run._checkpointed = run.generation
        return run


def check_pairing(config: RunConfig, registry: Registry) -> None:
    """A perception, codec or fitness made for other games is refused before anything runs."""
    game = registry.get("environment", config.env)
    env = game.spec.name
    for kind in ("perception", "codec", "fitness"):
        item = registry.get(kind, getattr(config, kind))
        games = item.spec.environments
        if games and env not in games:
            label = registry.label(kind, getattr(config, kind))
            default = getattr(game.spec, kind)
            try:
                is_default = registry.get(kind, default) is item or registry.get(
                    kind, f"{game.provider.distribution}:{default}") is item
            except GaframeError:
                is_default = False
            if is_default:  # the plugin's own pairing is wrong, not the user's choice
                raise PluginError("environment", f"names {label} as its default, but it declares "
                                                 f"environments={tuple(games)!r}, which leaves out {env!r}: add "
                                                 f"{env!r} to its environments (or make another {kind} the "
                                                 f"default)", f"environment {env!r} ({game.provider})")
            raise GaframeError(f"{label} is made for "
                               f"{', '.join(games)}, not for {env!r}; leave --{kind} out to use the game's own")


def create_engine(registry: Registry, name: str, options: Any, setup: EngineSetup) -> Any:
    """Build an engine from one setup object; a 0.1 factory that takes keywords still works."""
    factory = registry.spec("engine", name).load()
    try:
        params = inspect.signature(factory).parameters
    except (TypeError, ValueError):
        params = {}
    if "setup" in params:
        return registry.create("engine", name, options, setup=setup)
    deprecated(f"{registry.label('engine', name)}: an engine factory taking layout=, population=, ... is "
                f"deprecated since gaframe 0.2; take one argument, setup (gaframe.EngineSetup)")
    return registry.create("engine", name, options, **setup.as_kwargs())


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


def trusted_engine(engine: Any) -> bool:
    """Does the engine declare ``fresh_arrays = True`` (see ``gaframe.protocols.Engine``)? Then after
    its first population its ``ask()`` is checked for shape and dtype, not bit for bit, and the
    fitness cache and the checkpoint keep its arrays as they are; any other engine's are checked
    bit for bit and copied. A declaration, not a list of names: a third party's engine gets the
    same path by saying the same (``gaframe.testing.check_engine`` tests that it holds)."""
    return getattr(engine, "fresh_arrays", False) is True

#: The checkpoint's layout: 2 adds "format" and "config" (the configuration that made it).
CHECKPOINT_FORMAT = 2

#: A running ``gaframe run`` writes its checkpoint at most this often (seconds), and at every stop.
CHECKPOINT_SECONDS = 1.0


#: Settings a resume may change: the generation limit, and the guards against endless episodes
#: (they change no episode that ends; one that does not ends the run with an error).
UNPLAYED = frozenset({"generations", "max_steps", "episode_seconds"})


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
