"""What each component's factory must return. Plain ``typing.Protocol`` classes:
a plugin implements the methods, it subclasses nothing.

``gaframe.testing`` checks an implementation against these in one line.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import TYPE_CHECKING, Any, Mapping, Protocol, Sequence, runtime_checkable

import numpy as np

from gaframe.contract.table import TableLayout

if TYPE_CHECKING:
    from gaframe.contract.episodes import Episodes


@runtime_checkable
class Environment(Protocol):
    """A game with Gymnasium's signatures (no Gymnasium dependency).

    ``reset`` receives a seed of its own for every episode. Scenarios (courses,
    levels) are the kernel's: a spec with ``scenario_option="course"`` gets one game
    per course, and the game is written for one. Optional attributes the kernel reads:

    - ``label`` (str): how reports name this game's scenario (``"course oval"``).
    - ``deterministic`` (bool): overrides the spec's, for a game whose
      determinism depends on its options (every scenario's game must say so).
    - ``supports_batch(perception, codec) -> bool`` and
      ``rollout_batch(tables, *, seed) -> Episodes``: a fast path that plays a
      whole population at once; the kernel asks ``supports_batch`` with the run's
      live perception and codec and uses the batch path when it says True.
      ``tables`` is an (N, 2**n, m) int64 array of action codes; the ``Episodes``
      must have N rows and the same columns (``info`` keys) as the reference
      path's final info dicts, ``visited`` an (N, 2**n) bool array.
    - ``batch_refusal(perception, codec) -> str``: why ``supports_batch`` says no (what is
      missing), added to ``--rollout batch``'s one-line error.
    - ``batch_exact`` (bool): the batch path computes each table's expected episode (from a
      known transition table) instead of sampling one: the kernel treats its fitness as
      exact (cached, never held to held-out seeds, ``solved_on = "exact"``).
    - ``behaviour(episodes) -> (E, d) array`` and ``behaviour_names``: a behaviour descriptor
      per episode for engines that want one (:mod:`gaframe.contract.outcome`); without it an
      engine gets the entries each episode read.
    - ``credit(episodes) -> (E, 2**n) array or None``: how well each episode's table does from
      the moments it reads each entry (NaN: not known), for engines that want credit; without it,
      or where it returns None, each episode's fitness at the entries it read.
    - ``suggested_settings`` (dict): the ``engine``, ``mutation``, ``mutation_rate`` and
      ``generations`` of a run that leaves them unset (a suggested operator and rate go with
      the suggested engine only; the user's settings always win).
    - ``cap_option`` (str): the game's own option that ends its episodes sooner (a step cap),
      named beside ``--max-steps`` when an episode outlasts the run's step limit.
    - ``draw(episodes, path, envs=None)``: draw the elitist's episodes (a list of
      ``Episode`` with ``trace``, one per scenario; ``envs[i]`` played
      ``episodes[i]``) to a PNG.
    - 0.1, still read: ``scenarios`` (int) and ``aggregate`` (``"mean"``/``"min"``)
      for a game that holds its scenarios itself; it then gets
      ``options={"scenario": i}`` in ``reset``, ``scenario=i`` in ``rollout_batch``
      and ``draw(episodes, path)``.
    """

    def reset(
        self, *, seed: int | None = None, options: Mapping[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]: ...

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]: ...


@runtime_checkable
class Perception(Protocol):
    """Observation -> an n-bit code in ``[0, 2**n)``.

    ``describe(code) -> str`` (optional) names a code in words for ``elitist.json`` and
    ``gaframe explain``; without it a code is shown by its n bits.
    """

    n: int

    def __call__(self, observation: Any) -> int: ...


@runtime_checkable
class ActionCodec(Protocol):
    """A k-bit code -> the action ``Environment.step`` takes.

    ``names`` has exactly ``2**k`` entries: every code is an action, so no
    genome is invalid. A game with three actions says what the fourth code does.
    ``describe_series(codes) -> str`` (optional) names a series of m codes in words
    (else the names are joined by ", "). Codes whose ``decode`` values are equal (``==``)
    are one action to ``gaframe explain``'s ablation.
    """

    k: int
    names: Sequence[str]

    def decode(self, code: int) -> Any: ...


@runtime_checkable
class Fitness(Protocol):
    """A batch of finished episodes -> one fitness in [0, 1] per episode."""

    def __call__(self, episodes: Episodes) -> np.ndarray: ...


@runtime_checkable
class Selection(Protocol):
    """Fitness of the population -> ``count`` parent indices into it."""

    def __call__(self, fitness: np.ndarray, count: int, rng: np.random.Generator) -> np.ndarray: ...


@runtime_checkable
class Crossover(Protocol):
    """Two (P, L) parent arrays -> a (P, L) boolean swap mask.

    Where the mask is True the two children exchange their parents' bits, so
    every child bit comes from one parent at the same position by construction.
    """

    def __call__(self, a: np.ndarray, b: np.ndarray, rng: np.random.Generator) -> np.ndarray: ...


@runtime_checkable
class Mutation(Protocol):
    """A (P, L) bit array -> a mutated copy, at ``rate`` (whose meaning the operator documents)."""

    def __call__(
        self, genomes: np.ndarray, rate: float, rng: np.random.Generator, layout: TableLayout
    ) -> np.ndarray: ...


@dataclass(frozen=True)
class EngineSetup:
    """Everything the kernel hands an engine factory, in one frozen object.

    The factory is called as ``factory(setup=EngineSetup(...), **user_options)``.
    ``selection``, ``crossover`` and ``mutation`` are the built components, each
    wrapped so that its output is checked; ``rng`` is the engine's own generator
    (``SeedSequence([seed, 0])``); ``initial`` is a starting population or None.
    """

    layout: TableLayout
    population: int
    selection: Selection
    crossover: Crossover
    mutation: Mutation
    crossover_rate: float
    mutation_rate: float
    elitism: int
    rng: np.random.Generator
    initial: np.ndarray | None = None

    def as_kwargs(self) -> dict[str, Any]:
        """The 0.1 keyword arguments, for engine factories written before the setup object."""
        return {f.name: getattr(self, f.name) for f in fields(self)}


@runtime_checkable
class Engine(Protocol):
    """Ask/tell over a population of bit genomes, with its state as plain data.

    ``ask()`` returns a (population, L) uint8 array of 0/1 bits; the kernel checks it.

    Optional: ``fresh_arrays = True`` declares that no array ``ask()`` or ``state()``
    returns is changed afterwards (a new one each generation, or one that stays as it is),
    and that the populations are bred only from the outputs of the operators in the
    ``EngineSetup`` (checked by the kernel). The kernel then checks the first population
    bit for bit and later ones by shape and dtype, and keeps the arrays without copying
    them; ``gaframe.testing.check_engine`` fails an engine whose declaration does not hold.

    Optional: ``wants`` (a tuple of ``"behaviour"``, ``"usage"``, ``"info"``, ``"credit"``)
    with ``observe(outcome)``: each generation the kernel calls ``observe`` with a
    :class:`gaframe.Outcome` of the population ``ask()`` returned (behaviour descriptors,
    the share of episodes that read each entry, the episodes' info columns, each entry's
    credit), just before
    ``tell(fitness)``. An engine without ``wants`` is never asked and costs nothing extra.
    """

    generation: int

    def ask(self) -> np.ndarray: ...

    def tell(self, fitness: np.ndarray) -> None: ...

    def state(self) -> dict[str, Any]: ...

    def restore(self, state: Mapping[str, Any]) -> None: ...


@runtime_checkable
class Evaluator(Protocol):
    """Genomes -> fitness. The same genomes and seed give the same fitness, however many workers."""

    def evaluate(self, genomes: np.ndarray, seed: int) -> np.ndarray: ...

    def close(self) -> None: ...


@runtime_checkable
class Tracker(Protocol):
    """An experiment tracker: what a run did, sent where its users compare runs (MLflow, TensorBoard).

    Built once per run from the run's ``[track.NAME]`` options, and called by the kernel, never inside
    an episode:

    - ``start(run, resumed)`` before the first generation is played. ``run`` is the read-only
      :class:`gaframe.RunView` (``run.params``: the resolved configuration, flat; ``run.path``: the run
      directory, None for a run kept in memory). It may return a small JSON mapping (the tracker's run
      id, say); the kernel keeps it in the run directory's ``tracking.json``, and a resumed run's
      ``start`` gets it back as ``resumed`` (None for a new run), so it can continue the same record.
    - ``log(stats, fitness)`` after each generation: its ``history.csv`` row (:class:`gaframe.GenerationStats`)
      and a read-only copy of the generation's fitness array. It runs in the generation loop: keep it
      quick (buffer, and send in batches).
    - ``finish(run, result, files)`` once the run's files are written: the :class:`gaframe.RunResult`
      and the files of the run directory worth keeping (``elitist.json``, ``result.json``, the pictures).

    Optional: ``failed(run, status)`` when the run stops without finishing (``status`` is
    ``"interrupted"`` or ``"failed"``); ``sweep_started(sweep)`` in ``gaframe sweep`` before the
    first run, with ``sweep["directory"]``, ``sweep["params"]`` and ``sweep["runs"]``, returning options
    added to each run's ``[track.NAME]`` (a parent run's id), and ``sweep_finished(summary, files)``
    at its end with the rows of ``summary.csv``; ``attach(state, files)`` for files made after the run
    ended (``gaframe replay``'s animation), with what ``start`` returned.

    A tracker that writes in the background (``gaframe-mlflow``'s writer process) may return from
    ``finish`` or ``failed`` a mapping that the kernel merges into its state in ``tracking.json`` (the
    run id it learnt since ``start``), and may have ``wait()``: block until what it was sent is stored,
    raising if the store refused it, and return such a mapping too. ``gaframe run``, ``resume`` and
    ``sweep`` call ``wait()`` before they exit, so that refusal is still one error line and exit status 2.
    """

    def start(self, run: Any, resumed: Mapping[str, Any] | None) -> Mapping[str, Any] | None: ...

    def log(self, stats: Any, fitness: np.ndarray) -> None: ...

    def finish(self, run: Any, result: Any, files: Any) -> None: ...
