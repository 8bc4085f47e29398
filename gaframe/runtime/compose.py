"""Composing a run: a configuration in, every part built and checked, once.

:func:`compose` resolves the configuration against the registry, builds the game (the task and
any held-out task), the checked operators and the engine's setup, and checks the evaluator's
options, all before anything is written: a user's mistake costs one line and no file. The
:class:`Composition` it returns is frozen; the generation loop, the evaluation and the run
directory read it and never change it.
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass
from typing import Any

import numpy as np

from gaframe.contract.checks import Checked
from gaframe.contract.errors import GaframeError, PluginError, deprecated, say_once
from gaframe.contract.protocols import EngineSetup
from gaframe.contract.table import TableLayout
from gaframe.runtime.config import RunConfig
from gaframe.runtime.elitist import load_elitist_bits
from gaframe.runtime.evaluators import default_evaluator, importing_main_again
from gaframe.runtime.problem import Problem, Task
from gaframe.runtime.registry import Registry, check_options, get_registry
from gaframe.runtime.seeds import engine_rng
from gaframe.runtime.tracking import check_trackers

#: The kinds whose component a run makes, in the order ``result.json``'s versions list them.
COMPONENTS = ("environment", "perception", "codec", "fitness", "engine", "selection", "crossover", "mutation",
              "evaluator")


@dataclass(frozen=True, eq=False)
class Composition:
    """Everything a run is made of, built once from its configuration (:func:`compose`).

    ``config`` is the resolved configuration as ``config.toml`` records it (defaults filled in,
    the components' recorded options, the evaluator chosen); ``task`` the built game, which the
    serial evaluator, the final replay and the validation share; ``test_task`` the held-out
    scenarios' (``--set test=...``) or None; ``selection``, ``crossover`` and ``mutation`` the
    operators, each inside the kernel's checks; ``seed_elitist`` the genome ``--from`` starts from.
    Nothing in it changes afterwards: each engine it makes draws from a generator of its own.
    """

    registry: Registry
    config: RunConfig
    problem: Problem
    task: Task
    test_task: Task | None
    selection: Checked
    crossover: Checked
    mutation: Checked
    engine_label: str
    seed_from: str | None = None
    seed_elitist: np.ndarray | None = None

    @property
    def layout(self) -> TableLayout:
        return self.task.layout

    @property
    def deterministic(self) -> bool:
        return self.task.deterministic

    def setup(self, round: int = 1, elitist: np.ndarray | None = None) -> EngineSetup:
        """What an engine is built from: the first round's starts from ``--from``'s elitist if there is
        one, a later round's from ``elitist`` (the best of all rounds so far); each with a new generator,
        ``[seed, 0]`` for the first round, ``[seed, 3, round]`` for a later one."""
        cfg = self.config
        rng = engine_rng(cfg.seed, round)  # type: ignore[arg-type]
        start, where = (self.seed_elitist, str(self.seed_from)) if round == 1 else (elitist, f"round {round}")
        initial = self.seeded_population(start, rng, where) if start is not None else None
        return EngineSetup(layout=self.layout, population=cfg.population, selection=self.selection,
                           crossover=self.crossover, mutation=self.mutation, crossover_rate=cfg.crossover_rate,
                           mutation_rate=cfg.mutation_rate, elitism=cfg.elitism, rng=rng, initial=initial)

    def engine(self, round: int = 1, elitist: np.ndarray | None = None) -> Any:
        """A new engine for ``round`` (see :meth:`setup`)."""
        return create_engine(self.registry, self.config.engine, self.config.options.get("engine"),
                             self.setup(round, elitist))

    def seeded_population(self, elitist: np.ndarray, rng: np.random.Generator, where: str) -> np.ndarray:
        """Iterated learning: the elitist, half the population its mutants, the rest random."""
        return seeded_population(self.layout, self.config, self.mutation, elitist, rng, where)

    def evaluator(self) -> Any:
        """A new evaluator of the problem (a process pool, a cluster's client): the caller closes it."""
        cfg = self.config
        return self.registry.create("evaluator", cfg.evaluator, cfg.options.get("evaluator"), problem=self.problem)

    def versions(self) -> dict[str, str]:
        """Each distribution whose component the run uses, with its version."""
        cfg = self.config
        names = (cfg.env, cfg.perception, cfg.codec, cfg.fitness, cfg.engine, cfg.selection, cfg.crossover,
                 cfg.mutation, cfg.evaluator)
        out: dict[str, str] = {}
        for kind, name in zip(COMPONENTS, names):
            provider = self.registry.provider_of(kind, name)  # type: ignore[arg-type]
            out[provider.distribution] = provider.version
        return dict(sorted(out.items()))


def compose(config: RunConfig, registry: Registry | None = None, seed_from: Any = None) -> Composition:
    """Resolve ``config``, build and check every part of the run; nothing is written.

    In a worker process importing the user's script again (multiprocessing's spawn, a script that
    starts its run outside ``if __name__ == "__main__":``) it ends that worker quietly: the run in
    the script's own process says why, in one line, instead of a traceback from every worker."""
    if importing_main_again():
        raise SystemExit(1)
    reg = registry or get_registry()
    cfg = config.resolved(reg)
    for kind in ("engine", "selection", "crossover", "mutation", "evaluator"):
        if getattr(cfg, kind) is not None:
            reg.get(kind, getattr(cfg, kind))
    check_pairing(cfg, reg)
    check_trackers(cfg, reg)
    problem = Problem.of(cfg, reg)
    task = problem.task()  # the serial evaluator plays this one too
    if cfg.episodes > 1 and task.deterministic:
        say_once(f"{reg.label('environment', cfg.env)} is deterministic: its {cfg.episodes} episodes per "
                 f"scenario are the same episode, played {cfg.episodes} times; use --episodes 1")
    for kind in ("perception", "codec", "fitness"):  # what a component worked out goes into config.toml
        record = getattr(getattr(task, kind), "recorded_options", None)
        extra = {k: v for k, v in (record() if record else {}).items() if k not in cfg.options.get(kind, {})}
        if extra:
            cfg = cfg.with_options({kind: extra})
    cfg = with_suggestions(cfg, task, reg)  # engine, mutation, its rate: the user's, else the game's suggestion
    if cfg.evaluator is None:  # the fastest here for this task: serial where the batch path plays
        cfg = cfg.replace(evaluator=default_evaluator(task, cfg.population))
    layout = task.layout
    layout.check_population_fits(cfg.population)
    test_task = _held_out_task(problem, reg, layout)
    opts = cfg.options
    checked = {kind: Checked(reg.create(kind, getattr(cfg, kind), opts.get(kind)), kind,
                             reg.label(kind, getattr(cfg, kind)))
               for kind in ("selection", "crossover", "mutation")}
    seed_elitist = None
    if seed_from is not None:  # its table must fit this run's: checked now, before anything runs
        seed_elitist = load_elitist_bits(seed_from)
        check_fits(layout, seed_elitist, str(seed_from))
    evaluator_factory = reg.spec("evaluator", cfg.evaluator).load()
    check_options(evaluator_factory, opts.get("evaluator", {}), f"evaluator {cfg.evaluator!r}",
                  reserved={"problem"})
    return Composition(registry=reg, config=cfg, problem=problem, task=task, test_task=test_task,
                       selection=checked["selection"], crossover=checked["crossover"], mutation=checked["mutation"],
                       engine_label=reg.label("engine", cfg.engine),
                       seed_from=str(seed_from) if seed_from is not None else None, seed_elitist=seed_elitist)


def with_suggestions(cfg: RunConfig, task: Task, registry: Registry) -> RunConfig:
    """The settings a run left unset (``engine``, ``mutation``, ``mutation_rate``, ``generations``: None) from
    the built game's ``suggested_settings`` (the Gymnasium bridge suggests the credit engine with entry
    mutation at 0.02 for 1000 generations on the toy-text grids it scores exactly), else the paper's: the
    generational GA with bit flips at 0.05 for 100 generations. A suggested engine or operator that is not
    installed is said once and the default played; a suggested mutation operator and rate go with the
    suggested engine only."""
    from gaframe.runtime.config import (DEFAULT_ENGINE, DEFAULT_GENERATIONS, DEFAULT_MUTATION, DEFAULT_MUTATION_RATE,
                                        SUGGESTIBLE)

    suggested = getattr(task.env, "suggested_settings", None) or {}
    if not isinstance(suggested, dict) or any(k not in SUGGESTIBLE for k in suggested):
        raise PluginError("environment", f"suggested_settings must be a dict with keys among "
                                         f"{', '.join(SUGGESTIBLE)}, got {suggested!r}", task.who("environment"))
    changes: dict[str, Any] = {}
    suggested_plays = cfg.engine is None  # the suggested engine (if any) is what the run plays
    if cfg.engine is None:
        engine = suggested.get("engine")
        changes["engine"] = DEFAULT_ENGINE
        if isinstance(engine, str) and engine:
            try:
                changes["engine"] = registry.qualified(registry.get("engine", engine))
            except GaframeError:
                suggested_plays = False
                say_once(f"{task.who('environment')} suggests the engine {engine!r}, which is not installed; "
                         f"playing {DEFAULT_ENGINE} (install the distribution that registers it, or pass --engine)")
    if cfg.mutation is None:  # so does a suggested mutation operator
        operator = suggested.get("mutation") if suggested_plays else None
        changes["mutation"] = DEFAULT_MUTATION
        if isinstance(operator, str) and operator:
            try:
                changes["mutation"] = registry.qualified(registry.get("mutation", operator))
            except GaframeError:
                say_once(f"{task.who('environment')} suggests the mutation {operator!r}, which is not installed; "
                         f"playing {DEFAULT_MUTATION}")
    if cfg.mutation_rate is None:  # a suggested rate goes with the suggested engine, where that is what plays
        rate = suggested.get("mutation_rate") if suggested_plays or "engine" not in suggested else None
        ok = isinstance(rate, (int, float)) and not isinstance(rate, bool) and 0 <= rate <= 1
        changes["mutation_rate"] = float(rate) if ok else DEFAULT_MUTATION_RATE
    if cfg.generations is None:
        count = suggested.get("generations")
        ok = isinstance(count, int) and not isinstance(count, bool) and count >= 1
        changes["generations"] = count if ok else DEFAULT_GENERATIONS
    return cfg.replace(**changes) if changes else cfg


def _held_out_task(problem: Problem, registry: Registry, layout: TableLayout) -> Task | None:
    """The held-out scenarios' task (``--set test=...``), built now: a bad one is refused before anything runs."""
    held_out = problem.held_out(registry)
    try:
        test_task = held_out.build(registry) if held_out is not None else None
    except GaframeError as exc:
        if isinstance(exc, PluginError):
            raise
        raise GaframeError(f"test=: {exc}") from None
    if test_task is not None and test_task.layout != layout:
        raise GaframeError(f"test= scenarios need a table of {test_task.layout.genome_length} bits, "
                           f"training's has {layout.genome_length}: hold out scenarios of the same game")
    return test_task


def check_fits(layout: TableLayout, elitist: np.ndarray, where: str) -> None:
    if elitist.shape[0] != layout.genome_length:
        raise GaframeError(
            f"{where}: its elitist has {elitist.shape[0]} bits, this run's table needs "
            f"{layout.genome_length} (n={layout.n}, k={layout.k}, m={layout.m})"
        )


def seeded_population(layout: TableLayout, config: RunConfig, mutation: Any, elitist: np.ndarray,
                      rng: np.random.Generator, where: str) -> np.ndarray:
    """Iterated learning: the elitist, half the population its mutants (at the run's mutation rate),
    the rest random."""
    check_fits(layout, elitist, where)
    size = config.population
    population = layout.random(size, rng)
    mutants = size // 2
    population[:mutants] = mutation(np.repeat(elitist[None, :], mutants, axis=0), config.mutation_rate, rng, layout)
    population[0] = elitist
    return population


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


def trusted_engine(engine: Any) -> bool:
    """Does the engine declare ``fresh_arrays = True`` (see ``gaframe.protocols.Engine``)? Then after
    its first population its ``ask()`` is checked for shape and dtype, not bit for bit, and the
    fitness cache and the checkpoint keep its arrays as they are; any other engine's are checked
    bit for bit and copied. A declaration, not a list of names: a third party's engine gets the
    same path by saying the same (``gaframe.testing.check_engine`` tests that it holds)."""
    return getattr(engine, "fresh_arrays", False) is True
