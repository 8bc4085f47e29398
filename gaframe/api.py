"""The Python API: evolve, inspect, play and save from a script or a notebook.

``gaframe.evolve("vehicle", seed=1, course="pillars")`` is ``gaframe run --env vehicle
--seed 1 --set course=pillars``: the same names, the same defaults, the same run. A
keyword that is a run setting (``selection``, ``generations``, ``mutation_rate``, ...)
sets it; any other keyword is an option of the environment; ``options=`` holds options of
any component by kind, as ``[options.<kind>]`` in a config file. Without ``out=`` nothing
is written to disk until ``result.save(path)``.
"""

from __future__ import annotations

import base64
import html
import signal
import tempfile
import threading
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from gaframe.contract.errors import GaframeError
from gaframe.contract.table import TableLayout
from gaframe.runtime.config import OPTION_KINDS, RunConfig

SETTINGS = set(RunConfig.field_names()) - {"env", "options"}


class History(list):
    """One plain record (a dict) per generation: generation, best, mean, std, evaluations, seconds."""

    def to_pandas(self) -> Any:
        try:
            import pandas
        except ImportError:
            raise GaframeError("history.to_pandas() needs pandas: pip install pandas") from None
        return pandas.DataFrame(list(self))

    def column(self, name: str) -> list[Any]:
        return [row[name] for row in self]


class Played:
    """Episodes of one table on every scenario: ``fitness``, ``scenario_fitness``, ``names``, ``episodes``."""

    def __init__(self, task: Any, episodes: list[Any]) -> None:
        self.episodes = episodes
        self.fitness = task.fitness_of(episodes)
        self.scenario_fitness = task.scenario_fitness(episodes)
        self.names = [task.scenario_name(s) for s in range(task.scenarios)]

    def __repr__(self) -> str:
        parts = ", ".join(f"{n}: {f:.4f}" for n, f in zip(self.names, self.scenario_fitness))
        return f"Played(fitness={self.fitness:.4f}; {parts})"


class Policy:
    """The elitist as a controller: ``policy(observation) -> action`` for the game's ``step``.

    With action series (m > 1) the policy plays the entry's m actions in turn and
    perceives again after the last; ``reset()`` starts a new episode.
    """

    def __init__(self, table: np.ndarray, perception: Any, codec: Any) -> None:
        self.table, self.perception = table, perception
        self.actions = [codec.decode(c) for c in range(1 << codec.k)]
        self.reset()

    def reset(self) -> None:
        self._series: list[int] = []

    def __call__(self, observation: Any) -> Any:
        """The next action, as the game's ``step`` takes it (the codec's decoding of :meth:`code`)."""
        return self.actions[self.code(observation)]

    def code(self, observation: Any) -> int:
        """The next action's code in ``[0, 2**k)``: what a Gymnasium ``Discrete(2**k)`` action space takes."""
        if not self._series:
            from gaframe.contract.checks import check_code

            perceived = check_code(self.perception(observation), len(self.table), observation)
            self._series = [int(c) for c in self.table[perceived]]
        return self._series.pop(0)


class Elitist:
    """The best table a run found: its bits, its table of action codes, its rules in words."""

    def __init__(self, run: Any) -> None:
        self._run = run
        self.bits: np.ndarray = run.best_genome.copy()
        self.layout: TableLayout = run.layout
        self.table: np.ndarray = self.layout.decode(self.bits)
        self.fitness: float = run.best_fitness

    def _described(self) -> dict[str, Any]:
        if self._run.elitist is None:
            from gaframe.runtime.elitist import describe_elitist

            episodes = self._run.task.play(self._run.best_genome, self._run.best_seed)
            self._run.elitist = describe_elitist(self._run.task, self._run.best_genome, self._run.best_fitness,
                                                 episodes)
        return self._run.elitist

    def rules(self) -> list[str]:
        """The entries the elitist used, in words: the same lines as ``elitist.json``'s ``rules``."""
        return list(self._described()["rules"])

    def policy(self) -> Policy:
        """A callable observation -> action, with the run's perception and codec."""
        return Policy(self.table, self._run.task.perception, self._run.task.codec)

    def play(self, **env_options: Any) -> Played:
        """Play every scenario, the run's or others' (``play(course="hairpin")``), recording each step."""
        from gaframe.runtime.compose import check_pairing
        from gaframe.runtime.problem import Problem

        if env_options:
            config = self._run.config.with_options({"env": env_options}).resolved(self._run.registry)
            check_pairing(config, self._run.registry)
            task = Problem.of(config, self._run.registry).build()
        else:
            task = self._run.task
        if task.layout != self.layout:
            raise GaframeError(f"the elitist's table is {self.layout.to_dict()}; these options need "
                               f"{task.layout.to_dict()}")
        return Played(task, task.play(self.bits, self._run.best_seed))

    def __repr__(self) -> str:
        return f"Elitist(fitness={self.fitness:.4f}, layout={self.layout.to_dict()})"


class Result:
    """A run, finished or stopped: what ``gaframe run`` prints and writes, as Python objects."""

    def __init__(self, run: Any) -> None:
        self._run = run

    # -- what result.json holds ------------------------------------------------------------------
    @property
    def best_fitness(self) -> float:
        return self._run.best_fitness

    @property
    def solved(self) -> bool:
        return self._run.generation_solved is not None

    @property
    def generation_solved(self) -> int | None:
        return self._run.generation_solved

    @property
    def generations(self) -> int:
        return self._run.engine.generation

    @property
    def evaluations(self) -> int:
        return self._run.evaluations

    @property
    def validation_fitness(self) -> float | None:
        return self._run.result.validation_fitness if self._run.result is not None else None

    @property
    def scenario_fitness(self) -> list[float]:
        return list(self._run.result.scenario_fitness) if self._run.result is not None else []

    @property
    def evaluation_path(self) -> str:
        return self._run.task.path

    @property
    def history(self) -> History:
        return History(dict(row) for row in self._run.history)

    @property
    def config(self) -> dict[str, Any]:
        """The resolved configuration: ``gaframe.evolve(**result.config)`` repeats the run exactly."""
        return self._run.config.to_dict()

    @property
    def directory(self) -> Path | None:
        return self._run.directory.path if self._run.directory is not None else None

    @property
    def elitist(self) -> Elitist:
        return Elitist(self._run)

    # -- doing things ------------------------------------------------------------------------------
    def save(self, path: str | Path) -> Path:
        """Write the run directory ``gaframe run --out PATH`` writes; PATH must not exist."""
        if self._run.directory is not None:
            raise GaframeError(f"this run is already in {str(self._run.directory.path)!r}")
        return self._run.save(path).path

    def resume(self, generations: int, *, on_generation: Callable[[Any], Any] | None = None) -> Result:
        """Continue to ``generations`` in all, exactly as an uncut run would have (in its directory, if it has one)."""
        run = self._run
        if generations <= run.engine.generation:
            raise GaframeError(f"the run already did {run.engine.generation} generations; "
                               f"pass generations > {run.engine.generation}")
        if run.generation_solved is not None:
            return self
        run.lengthen(generations)
        if run.directory is not None:
            run.directory.write_text("config.toml", run.config.to_toml())
        run.on_generation = on_generation
        _execute(run)
        return self

    # -- looking at it -----------------------------------------------------------------------------
    def __repr__(self) -> str:
        status = f"solved at generation {self.generation_solved}" if self.solved else \
            f"not solved in {self.generations} generations"
        held = "" if self.validation_fitness is None else f", validation_fitness={self.validation_fitness:.4f}"
        return f"Result({self._run.config.env}: best_fitness={self.best_fitness:.4f}{held}, {status})"

    def _repr_html_(self) -> str:
        """A notebook shows the fitness curve, the rules the elitist used, and the game's picture."""
        rows = "".join(f"<tr><td style='text-align:left'>{html.escape(rule)}</td></tr>"
                       for rule in self.elitist.rules()[:40])
        picture = self._picture()
        image = (f"<img src='data:image/png;base64,{base64.b64encode(picture).decode()}' style='max-width:480px'>"
                 if picture else "")
        return (f"<div><b>{html.escape(repr(self))}</b>{_curve_svg(self.history)}"
                f"<table><tr><th style='text-align:left'>rules the elitist used</th></tr>{rows}</table>"
                f"{image}</div>")

    def _picture(self) -> bytes:
        if self.directory is not None and (self.directory / "trajectory.png").exists():
            return (self.directory / "trajectory.png").read_bytes()
        task = self._run.task
        if not self._run.episodes or getattr(task.env, "draw", None) is None:
            return b""
        with tempfile.TemporaryDirectory() as tmp:
            target = Path(tmp) / "picture.png"
            try:
                task.draw(self._run.episodes[::task.episodes_per_scenario], target)
            except ImportError:  # no matplotlib: the curve and the rules still show
                return b""
            return target.read_bytes() if target.exists() else b""


def _curve_svg(history: Sequence[Mapping[str, Any]], width: int = 420, height: int = 120) -> str:
    """Best (solid) and mean (dashed) fitness per generation as an inline SVG, no plotting library."""
    if not history:
        return ""
    n = len(history)

    def points(key: str) -> str:
        xs = [4 + (width - 8) * (i / max(n - 1, 1)) for i in range(n)]
        ys = [height - 4 - (height - 8) * float(row[key]) for row in history]
        return " ".join(f"{x:.1f},{y:.1f}" for x, y in zip(xs, ys))

    return (f"<svg width='{width}' height='{height}' style='border:1px solid #ddd'>"
            f"<polyline fill='none' stroke='#1f77b4' stroke-width='2' points='{points('best')}'><title>best"
            f"</title></polyline><polyline fill='none' stroke='#1f77b4' stroke-dasharray='4 3' "
            f"points='{points('mean')}'><title>mean</title></polyline></svg>")


def _plain(value: Any) -> Any:
    """numpy scalars (``np.int64(3)`` from an ``np.arange`` loop) as the Python values a config holds."""
    return value.item() if isinstance(value, np.generic) else value


def _split(settings: Mapping[str, Any], options: Mapping[str, Any] | None) -> tuple[dict, dict]:
    run: dict[str, Any] = {}
    opts: dict[str, dict[str, Any]] = {}
    for kind, values in dict(options or {}).items():
        if kind in OPTION_KINDS:
            if not isinstance(values, Mapping):
                raise GaframeError(f"options[{kind!r}] must be a mapping of the {kind}'s options, got {values!r}"
                                   + (f"; to pick one, pass {kind}={values!r}" if kind != "env" else ""))
            opts.setdefault(kind, {}).update({k: _plain(v) for k, v in values.items()})
        else:  # a flat mapping: options of the environment
            opts.setdefault("env", {})[kind] = _plain(values)
    for key, value in settings.items():
        if key in SETTINGS:
            run[key] = _plain(value)
        else:
            opts.setdefault("env", {})[key] = _plain(value)
    return run, opts


def evolve(env: str, *, seed: int | None = None, out: str | Path | None = None,
           options: Mapping[str, Any] | None = None, on_generation: Callable[[Any], Any] | None = None,
           seed_from: str | Path | None = None, registry: Any = None, track: Any = None,
           **settings: Any) -> Result:
    """Evolve a controller for ``env``, as ``gaframe run --env ENV`` does, and return the result.

    ``on_generation(stats)`` is called after each generation (``stats.generation``,
    ``.best``, ``.mean``, ...) and stops the run by returning True. Ctrl-C stops at the end
    of the generation and returns the result so far. ``track`` logs the run to experiment
    trackers too, as ``--track`` does: a name (``"mlflow"``), a list of names, or a mapping of
    names to their options (``{"mlflow": {"tracking_uri": "http://localhost:5000"}}``). A tracker
    may finish writing after the result is returned (MLflow's writer is a process of its own:
    ``gaframe_mlflow.wait()`` waits for it, as ``gaframe run`` does before it exits).
    """
    from gaframe.runtime.run import Run

    run_settings, opts = _split(settings, options)
    config = RunConfig.from_mapping({"env": env, "seed": _plain(seed), **run_settings, "options": opts,
                                     "track": track or {}}, where="gaframe.evolve")
    run = Run(config, out, registry=registry, seed_from=seed_from, on_generation=on_generation,
              write=out is not None)
    _execute(run)
    return Result(run)


def _execute(run: Any) -> None:
    """Run, with Ctrl-C stopping at the end of the generation (in the main thread)."""
    stop = threading.Event()
    user = run.on_generation

    def on_generation(stats: Any) -> bool:
        asked = bool(user(stats)) if user is not None else False
        return asked or stop.is_set()

    run.on_generation = on_generation
    previous = None
    if threading.current_thread() is threading.main_thread():
        previous = signal.signal(signal.SIGINT, lambda *_: stop.set())
    try:
        run.execute()
    finally:
        run.on_generation = user
        if previous is not None:
            signal.signal(signal.SIGINT, previous)


def open_run(path: str | Path) -> Result:
    """A run directory (finished, or interrupted with a checkpoint) as a :class:`Result`."""
    from gaframe.contract.observed import RunResult
    from gaframe.runtime.run import Run

    run = Run.load(path)
    if (run.directory.path / "result.json").exists():
        data = run.directory.read_json("result.json")
        known = set(RunResult.__dataclass_fields__)
        run.result = RunResult(**{k: v for k, v in data.items() if k in known})
        if (run.directory.path / "elitist.json").exists():
            run.elitist = run.directory.read_json("elitist.json")
    return Result(run)


def load_policy(path: str | Path) -> Policy:
    """The elitist of a run directory as a controller: ``policy(observation) -> action``."""
    return open_run(path).elitist.policy()


def make_engine(layout: TableLayout, population: int = 100, *, engine: str | None = None,
                selection: str | None = None, crossover: str | None = None, mutation: str | None = None,
                crossover_rate: float | None = None, mutation_rate: float | None = None,
                elitism: int | None = None, seed: int | None = None,
                options: Mapping[str, Mapping[str, Any]] | None = None, registry: Any = None) -> Any:
    """The GA engine alone, for a simulator of your own: ``ask()`` -> genomes, ``tell(fitness)``.

    Names and defaults are ``gaframe run``'s (``gaframe-ga:generational``, tournament,
    one-point 0.9, bit-flip 0.05, elitism 1); every operator's output is checked as in a
    run. ``layout.decode(genomes)`` turns the genomes into tables of action codes.
    """
    from gaframe.contract.checks import Checked
    from gaframe.contract.protocols import EngineSetup
    from gaframe.runtime.compose import create_engine
    from gaframe.runtime.registry import get_registry

    registry = registry or get_registry()
    options = {k: dict(v) for k, v in dict(options or {}).items()}
    unknown = set(options) - {"engine", "selection", "crossover", "mutation"}
    if unknown:
        raise GaframeError(f"make_engine: options are by kind (engine, selection, crossover, mutation); "
                           f"unknown {', '.join(sorted(map(repr, unknown)))}")
    if seed is not None and (isinstance(seed, bool) or not isinstance(_plain(seed), int) or _plain(seed) < 0):
        raise GaframeError(f"seed must be an integer >= 0, got {seed!r}")
    defaults = RunConfig(env="-")
    from gaframe.runtime.config import DEFAULT_ENGINE, DEFAULT_MUTATION, DEFAULT_MUTATION_RATE

    if mutation_rate is None:
        mutation_rate = DEFAULT_MUTATION_RATE
    chosen = {"engine": engine or defaults.engine or DEFAULT_ENGINE, "selection": selection or defaults.selection,
              "crossover": crossover or defaults.crossover, "mutation": mutation or DEFAULT_MUTATION}
    config = defaults.replace(population=_plain(population), **chosen, **{k: _plain(v) for k, v in (
        ("crossover_rate", crossover_rate), ("mutation_rate", mutation_rate), ("elitism", elitism)) if v is not None})
    ops = {kind: Checked(registry.create(kind, chosen[kind], options.get(kind)), kind,
                         registry.label(kind, chosen[kind])) for kind in ("selection", "crossover", "mutation")}
    rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence([_plain(seed)] if seed is not None else None)))
    setup = EngineSetup(layout=layout, population=config.population, crossover_rate=config.crossover_rate,
                        mutation_rate=config.mutation_rate, elitism=config.elitism, rng=rng, **ops)
    return create_engine(registry, chosen["engine"], options.get("engine"), setup)
