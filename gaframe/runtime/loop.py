"""The generation loop: ask, evaluate, tell, observe; rounds and stop rules. It knows nothing of files.

A :class:`Search` holds what a run has learnt so far (the engine, the best genome, the history,
the rounds) and plays one generation at a time::

    population = engine.ask()                        # checked: shape, dtype, bits
    fitness = evaluation.evaluate(evaluator, population, generation)
    engine.observe(outcome)                          # only an engine that wants more (Engine.wants)
    engine.tell(fitness)                             # checked: generation + 1
    row -> history, then after(stats): the caller's checkpoint, progress, observers, stop

Random streams come from the run's master seed (:mod:`gaframe.runtime.seeds`): the engine draws
from ``[seed, 0]`` (``[seed, 3, round]`` in a later round), a generation's episodes from
``[seed, 1, generation]``. Fitness therefore depends on the genome, the seed and the generation
only: not on the evaluator or the number of its workers, and a restored search continues
exactly where it stopped.
"""

from __future__ import annotations

import math
import time
from typing import Any, Callable, NamedTuple

import numpy as np

from gaframe.contract.checks import check_genomes, raised
from gaframe.contract.errors import GaframeError, PluginError
from gaframe.contract.observed import GenerationStats
from gaframe.contract.outcome import engine_wants
from gaframe.runtime.cache import FitnessCache
from gaframe.runtime.compose import Composition, trusted_engine
from gaframe.runtime.evaluation import Evaluation
from gaframe.runtime.seeds import generation_seed, validation_seed

#: On a game that is not deterministic, a table whose training episode reaches the target is solved only if
#: its mean fitness over at least this many held-out evaluations (``--validation``, if more) reaches it too:
#: one lucky episode is not a solution.
CONFIRM_EVALUATIONS = 100


class Snapshot(NamedTuple):
    """What a checkpoint holds of a search, taken after a generation: the engine's state (numpy arrays and
    JSON values, copied where the engine might change them in place), the values never changed afterwards,
    and how many history rows it covers."""

    engine: dict[str, Any]
    best_genome: np.ndarray
    cache: FitnessCache
    best_fitness: float
    best_seed: int
    generation_solved: int | None
    evaluations: int
    elapsed: float
    round: int
    round_start: int
    improved_at: int
    round_starts: tuple[int, ...]
    rows: int
    confirmations: int = 0
    rejected: tuple[bytes, ...] = ()
    held: tuple[float, float, int] | None = None


class Search:
    """One run's search, generation by generation (see the module's docstring). Nothing is written."""

    def __init__(self, composition: Composition) -> None:
        self.composition = composition
        self.config = cfg = composition.config
        self.deterministic = composition.deterministic
        self.engine_label = composition.engine_label
        self.engine = composition.engine()
        self.wants = engine_wants(self.engine, self.engine_label)
        self.evaluation = Evaluation(cfg.seed, composition.deterministic,  # type: ignore[arg-type]
                                     composition.registry.label("evaluator", cfg.evaluator))
        self.evaluation.fresh_populations = trusted_engine(self.engine)  # (decided where the run makes its engine)
        self._scanned: Any = None  # the engine whose population was last checked bit for bit
        self._engine_arrays: dict[str, np.ndarray] = {}
        self.history: list[dict[str, Any]] = []
        # a copy of each generation's fitness, made before tell() (which may change it) for those who read it
        self.keep_fitness = False
        self.last_fitness: np.ndarray | None = None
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
        self.elapsed = 0.0
        # a game that is not deterministic: held-out evaluations spent on candidates, and the candidates
        # (packed bits) that reached the target in training but not on held-out seeds
        self.confirmations = 0
        self.rejected: set[bytes] = set()
        # the candidate with the best held-out mean so far, the elitist once there is one: (held-out mean,
        # its training fitness, its episode seed), its genome in best_genome
        self.held: tuple[float, float, int] | None = None
        self.held_genome: np.ndarray | None = None

    @property
    def fresh_populations(self) -> bool:
        return self.evaluation.fresh_populations

    @property
    def evaluations(self) -> int:
        return self.evaluation.evaluations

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

    def next_round(self) -> None:
        """Start the next round from the elitist, as ``--from`` starts a run from another run's:
        a new population holding the elitist (the best of all rounds so far), mutants of it (at the
        run's mutation rate) up to half the population and random tables for the rest, bred by a new
        engine with its own generator (``SeedSequence([seed, 3, round])``); generations go on counting."""
        assert self.best_genome is not None
        self.round += 1
        self.round_start = self.improved_at = self.generation
        self.round_starts.append(self.round_start)
        self.engine = self.composition.engine(self.round, self.best_genome)
        self.wants = engine_wants(self.engine, self.engine_label)
        self.evaluation.fresh_populations = trusted_engine(self.engine)

    # -- the loop ---------------------------------------------------------------------------
    def run(self, evaluator: Any, after: Callable[[GenerationStats], bool]) -> None:
        """Play generations until the target is reached, the last round is over or ``after(stats)``
        (called after each generation) returns True."""
        cfg = self.config
        total = cfg.generations * cfg.rounds
        start = time.perf_counter() - self.elapsed
        while self.generation_solved is None:
            if self.round_over:
                if self.round >= cfg.rounds:
                    break
                self.next_round()
            if after(self.step(evaluator, start, total)):
                break

    def step(self, evaluator: Any, start: float, total: int) -> GenerationStats:
        """One generation: its row is appended to ``history``; ``start`` is the loop's
        ``time.perf_counter()`` origin, ``total`` the run's generation limit over all rounds."""
        cfg = self.config
        population = self.ask()
        if self.wants:  # an engine that sees more than the fitness: observe(outcome) before tell(fitness)
            fitness, outcome = self.evaluation.outcome(evaluator, population, self.generation, self.wants)
            self.observe(outcome)
        else:
            fitness = self.evaluation.evaluate(evaluator, population, self.generation)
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
        deterministic = self.deterministic
        if self.keep_fitness:
            self.last_fitness = fitness.copy()
        candidate = None
        if not deterministic and top >= cfg.target:  # kept before tell(), which may breed in place
            candidate = (population[best].copy(), generation_seed(cfg.seed, self.generation))  # type: ignore[arg-type]
        del population  # no reference of the loop's while the engine breeds: it may let the array go (100,000 tables)
        self.tell(fitness)
        generation = self.generation
        if improved:
            self.improved_at = generation
        if deterministic:
            if self.best_fitness >= cfg.target:
                self.generation_solved = generation
        elif candidate is not None:
            self.hold(candidate[0], top, candidate[1], generation)
        if self.held is not None and improved and self.generation_solved is None:
            self.best_genome = self.held_genome  # a new training best that held worse: the elitist stays the held one
            self.best_fitness, self.best_seed = self.held[1], self.held[2]
        self.elapsed = time.perf_counter() - start
        row = {"generation": generation, "best": top, "mean": mean, "std": std,
               "evaluations": self.evaluation.evaluations, "seconds": round(self.elapsed, 4), "round": self.round}
        if self.curves:  # an engine's own curves (novelty, coverage): history.csv's engine.NAME columns
            row.update(self._curves())
        self.history.append(row)
        return GenerationStats.of(row, total, checked=True)

    def hold(self, genome: np.ndarray, fitness: float, seed: int, generation: int) -> None:
        """Hold a table whose training evaluation reached the target to the held-out seeds: solved if its mean
        there (over ``CONFIRM_EVALUATIONS``, or ``--validation`` if more; the seeds the final validation uses)
        reaches the target too. The candidate with the best mean so far is the elitist; a table that fell
        short is not held again."""
        key = np.packbits(genome).tobytes()
        if key in self.rejected:
            return
        cfg, task = self.config, self.composition.task
        count = max(CONFIRM_EVALUATIONS, cfg.validation)
        one = genome[None, :]
        mean = float(np.mean([task.evaluate(one, validation_seed(cfg.seed, i))[0]  # type: ignore[arg-type]
                              for i in range(count)]))
        self.confirmations += count
        if self.held is None or mean > self.held[0]:
            self.held, self.held_genome = (mean, fitness, seed), genome
            self.best_genome, self.best_fitness, self.best_seed = genome, fitness, seed
        if mean >= cfg.target:
            self.generation_solved = generation
        else:
            self.rejected.add(key)

    def ask(self) -> np.ndarray:
        genomes = self._engine("ask")
        # every bit of the first population an engine hands out (new, seeded, restored); later ones of an
        # engine that breeds only from checked operators' outputs: their shape and dtype
        bits = not self.evaluation.fresh_populations or self._scanned is not self.engine
        try:
            checked = check_genomes(genomes, self.config.population, self.composition.layout.genome_length, bits)
        except PluginError as exc:
            raise exc.named(self.engine_label) from None
        self._scanned = self.engine
        return checked

    def _engine(self, method: str, *args: Any) -> Any:
        """The engine's ``method(*args)``; what it raises (other than a GaframeError) names the engine."""
        try:
            return getattr(self.engine, method)(*args)
        except GaframeError:
            raise
        except Exception as exc:  # noqa: BLE001
            raise raised("engine", exc, f" in {method}()").named(self.engine_label) from exc

    def observe(self, outcome: Any) -> None:
        self._engine("observe", outcome)

    @property
    def curves(self) -> bool:
        """Does the engine draw curves of its own (``curves() -> {name: number}``, called after each tell)?"""
        return callable(getattr(self.engine, "curves", None))

    def _curves(self) -> dict[str, float]:
        """The engine's ``curves()`` after this generation's tell, checked: ``engine.NAME`` -> a float."""
        from gaframe.contract.outcome import check_curves

        checked = check_curves(self._engine("curves"), self.engine_label)
        return {f"engine.{k}": v for k, v in checked.items()}

    def tell(self, fitness: np.ndarray) -> None:
        before = self.engine.generation
        self._engine("tell", fitness)
        if self.engine.generation != before + 1:
            raise PluginError("engine", f"tell() must advance generation by one: it was {before}, it is "
                                        f"{self.engine.generation!r}", self.engine_label)

    # -- checkpoints --------------------------------------------------------------------------
    def snapshot(self) -> Snapshot:
        """The search's state after its last generation, for a checkpoint. Cheap: the engine's state (its
        arrays copied only where the engine may change them in place) and references to values never
        changed afterwards."""
        assert self.best_genome is not None
        try:
            state = dict(self.engine.state())
        except GaframeError:
            raise
        except Exception as exc:  # noqa: BLE001
            raise raised("engine", exc, " in state()").named(self.engine_label) from exc
        if not self.evaluation.fresh_populations:  # arrays the engine may change in place: copied now
            state = {k: self._kept(k, v) if isinstance(v, np.ndarray) else v for k, v in state.items()}
        return Snapshot(state, self.best_genome, self.evaluation.cache, self.best_fitness, self.best_seed,
                        self.generation_solved, self.evaluation.evaluations, self.elapsed, self.round,
                        self.round_start, self.improved_at, tuple(self.round_starts), len(self.history),
                        self.confirmations, tuple(sorted(self.rejected)) if self.rejected else (), self.held)

    def _kept(self, key: str, array: np.ndarray) -> np.ndarray:
        """An engine's state array as the checkpoint keeps it until written: a copy where the engine
        might change it in place (the first time, and whenever it hands back memory it handed back
        the generation before), else the array itself (the GA's is new every generation)."""
        last = self._engine_arrays.get(key)
        self._engine_arrays[key] = array
        return array.copy() if last is None or np.may_share_memory(array, last) else array

    def restore(self, engine_state: dict[str, Any], best_genome: np.ndarray, meta: dict[str, Any],
                cache: FitnessCache) -> None:
        """Continue from a checkpoint's state (``meta`` as :class:`~gaframe.runtime.recorder.Recorder`
        writes it)."""
        self.engine.restore(engine_state)
        self.best_genome = best_genome
        self.best_fitness = float(meta["best_fitness"])
        self.best_seed = int(meta["best_seed"])
        self.generation_solved = meta["generation_solved"]
        self.evaluation.evaluations = int(meta["evaluations"])
        self.elapsed = float(meta["elapsed"])
        rounds = meta.get("rounds") or {}  # a checkpoint from before rounds: one round
        self.round = int(rounds.get("round", 1))
        self.round_start = int(rounds.get("start", 0))
        self.improved_at = int(rounds.get("improved_at", 0))
        self.round_starts = [int(g) for g in rounds.get("starts", [0])]
        self.history = list(meta["history"])
        self.evaluation.cache = cache
        confirm = meta.get("confirm") or {}  # a checkpoint from before confirmations: none made
        self.confirmations = int(confirm.get("evaluations", 0))
        self.rejected = {bytes.fromhex(h) for h in confirm.get("rejected", [])}
        held = confirm.get("held")
        self.held = (float(held[0]), float(held[1]), int(held[2])) if held else None
        self.held_genome = best_genome


def mean_std(values: np.ndarray) -> tuple[float, float]:
    """``(values.mean(), values.std())`` of a 1-d float64 array, the same numbers as numpy's (the same
    sums, in the same order), at a quarter of the calls' overhead."""
    count = values.shape[0]
    mean = float(np.add.reduce(values)) / count
    deviations = values - mean
    np.multiply(deviations, deviations, out=deviations)
    return mean, math.sqrt(float(np.add.reduce(deviations)) / count)  # both IEEE: the same bits as np.sqrt
