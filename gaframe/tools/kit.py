"""Conformance checks a plugin author calls in one line from their own tests.

Like Gymnasium's ``check_env``: each check raises ``AssertionError`` with a
message that says what the component did wrong, and returns quietly when it
conforms::

    from gaframe.testing import check_environment, check_plugin
    def test_my_game():
        check_environment(MyGame(), MyPerception(), MyCodec())
        check_plugin("environment", "mygame")     # as a run builds it, defaults included

``check_plugin(kind, name)`` checks a registered component of any kind by name,
building it as a run would. The checks use the same functions a run uses on
every value a plugin hands the kernel (``gaframe.contract``), so what the kit
passes a run accepts, and the messages are the same.
"""

from __future__ import annotations

import contextlib
import json
from typing import Any, Iterator, Sequence

import numpy as np

from gaframe.contract import checks as contract
from gaframe.contract.episodes import Episodes
from gaframe.contract.errors import GaframeError, PluginError
from gaframe.contract.outcome import check_behaviour
from gaframe.contract.table import TableLayout
from gaframe.runtime.problem import takes_keyword
from gaframe.runtime.rollout import rollout


def _fail(what: str, message: str) -> None:
    raise AssertionError(f"{what}: {message}")


@contextlib.contextmanager
def _contract(what: str, during: str = "", names: dict[str, str] | None = None) -> Iterator[None]:
    """A contract violation (PluginError), or anything else the component raised, as the AssertionError
    a test reports, in the words a run prints.

    ``what`` names the component checked; ``names`` names the others playing with it by kind
    (``{"perception": "GoalDirection"}``), so a perception's bad code met while playing a game is
    the perception's, not the game's. ``during`` says what was being called (`` in supports_batch``).
    """
    try:
        yield
    except PluginError as exc:
        raise AssertionError(f"{exc.who or (names or {}).get(exc.kind) or what}: {exc.message}") from None
    except AssertionError:
        raise
    except Exception as exc:  # noqa: BLE001 - the component's bug: what a run would say of it
        raise AssertionError(f"{what}: {contract.raised('', exc, during).message}") from exc


def check_perception(perception: Any, observations: Sequence[Any] = ()) -> None:
    """``n`` is a small int and every observation maps to an int code in [0, 2**n)."""
    name = type(perception).__name__
    n = getattr(perception, "n", None)
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or not 0 <= n <= 30:
        _fail(name, f"n must be an integer in [0, 30], got {n!r}")
    with _contract(name):
        for obs in observations:
            contract.check_code(perception(obs), 1 << n, obs)
    describe = getattr(perception, "describe", None)
    if describe is not None:
        for code in range(min(1 << n, 64)):
            with _contract(name, f" in describe({code})"):
                text = describe(code)
            if not isinstance(text, str):
                _fail(name, f"describe({code}) must return a str, got {text!r}")


def check_codec(codec: Any) -> None:
    """``k`` >= 1, ``names`` names all 2**k codes, and every code decodes."""
    name = type(codec).__name__
    k = getattr(codec, "k", None)
    if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or not 1 <= k <= 16:
        _fail(name, f"k must be an integer in [1, 16], got {k!r}")
    names = list(getattr(codec, "names", []))
    if len(names) != 1 << k or not all(isinstance(x, str) and x for x in names):
        _fail(name, f"names must hold {1 << k} non-empty strings, one per code, got {names!r}")
    for code in range(1 << k):
        with _contract(name, f" in decode({code})"):
            codec.decode(code)


def _check_series(codec: Any, m: int) -> None:
    """The codec's optional ``describe_series`` names a series of ``m`` codes (Python ints) with a str."""
    describe_series = getattr(codec, "describe_series", None)
    if describe_series is None:
        return
    name = type(codec).__name__
    codes = [c % (1 << int(codec.k)) for c in range(m)]
    with _contract(name, f" in describe_series({codes})"):
        text = describe_series(codes)
    if not isinstance(text, str):
        _fail(name, f"describe_series({codes}) must return a str, got {text!r}")


def _trace_key(episode: Any) -> str:
    return repr([sorted(t.items()) for t in episode.trace]) + repr(episode.reward)


def check_environment(env: Any, perception: Any, codec: Any, *, seeds: Sequence[int] = (0, 1, 2),
                      tables: int = 3, steps: int = 2000, deterministic: bool | None = None,
                      series_length: int = 1, pictures: bool = True) -> None:
    """A game plays whole episodes by the contract, repeatably, and its batch path agrees.

    For every seed and a few random tables, whole episodes (up to ``steps`` steps) on
    every scenario: Gymnasium's ``reset``/``step`` signatures, every perception code in
    ``[0, 2**n)``, the same seed and table giving the same episode. A game declared
    ``deterministic`` must give the same episode for different seeds too. A game with
    ``supports_batch`` and ``rollout_batch`` is played both ways: the same columns, and
    equal values for a deterministic game. With ``pictures``, the game's optional ``render``,
    ``replay_moments`` and ``draw`` (what ``gaframe replay`` and a run's last picture call) are
    called on a recorded episode too: a frame of the right kind, frame indices within the episode,
    a PNG written where it was asked for. A game's ``behaviour(episodes)`` must give one finite row
    per episode, as wide as its ``behaviour_names``; its ``credit(episodes)`` None or one row per
    episode of a finite value or NaN per entry.
    """
    name = type(env).__name__
    check_codec(codec)
    check_perception(perception)
    scenarios = getattr(env, "scenarios", 1)
    if isinstance(scenarios, bool) or not isinstance(scenarios, (int, np.integer)) or scenarios < 1:
        _fail(name, f"scenarios must be an integer >= 1, got {scenarios!r}")
    if getattr(env, "aggregate", "mean") not in ("mean", "min"):
        _fail(name, "aggregate must be 'mean' or 'min'")
    if deterministic is None:
        deterministic = bool(getattr(env, "deterministic", False))
    layout = TableLayout(int(perception.n), int(codec.k), series_length)
    _check_series(codec, layout.m)
    rng = np.random.default_rng(0)
    random_tables = layout.decode(layout.random(tables, rng))
    names = _names(env, perception, codec)
    last = None
    for scenario in range(int(scenarios)):
        options = {"scenario": scenario}
        for t, table in enumerate(random_tables):
            first = None
            for seed in seeds:
                with _contract(name, names=names):
                    a, b = (rollout(env, perception, table, codec, seed=seed, options=options, record=True,
                                    max_steps=steps) for _ in range(2))
                if _trace_key(a) != _trace_key(b):
                    _fail(name, f"two episodes with seed {seed} and the same table differ (scenario {scenario}): "
                                f"the game must be repeatable per seed (draw randomness from reset's seed)")
                if deterministic and first is not None and _trace_key(a) != _trace_key(first):
                    _fail(name, f"declared deterministic, but seeds {seeds[0]} and {seed} give different episodes "
                                f"(scenario {scenario}, table {t}); declare deterministic=False, or make the "
                                f"`deterministic` attribute depend on the options")
                first = first or a
                last = a
    if hasattr(env, "behaviour"):  # a behaviour descriptor: one finite row per episode, the same width each time
        played = Episodes.stack([rollout(env, perception, t, codec, seed=seeds[0], options={"scenario": 0},
                                         max_steps=steps) for t in random_tables])
        with _contract(name, " in behaviour"):
            rows = check_behaviour(env.behaviour(played), len(random_tables), name)
        names_of = getattr(env, "behaviour_names", None)
        if names_of is not None and len(tuple(names_of)) != rows.shape[1]:
            _fail(name, f"behaviour_names names {len(tuple(names_of))} columns, behaviour(episodes) gives "
                        f"{rows.shape[1]}")
    if pictures and last is not None:
        check_pictures(env, last, seed=seeds[0])
    with _contract(name, " in supports_batch"):
        batched = hasattr(env, "rollout_batch") and getattr(env, "supports_batch", lambda p, c: False)(perception,
                                                                                                      codec)
    if batched:
        check_batch(env, perception, codec, layout=layout, seeds=seeds, deterministic=deterministic, steps=steps)
    if hasattr(env, "credit"):  # each entry's credit: one row per episode, a value or NaN per entry
        _check_credit(env, perception, codec, random_tables, layout, batched, seeds[0], steps, name)


def _check_credit(env: Any, perception: Any, codec: Any, tables: np.ndarray, layout: TableLayout, batched: bool,
                  seed: int, steps: int, name: str) -> None:
    """A game's ``credit(episodes)`` on episodes played as a run plays them (the batch path where it has one,
    else the reference path): None, or (E, entries) of finite values and NaN."""
    from gaframe.contract.outcome import check_credit

    with _contract(name):
        if batched:
            keywords = {"scenario": 0} if takes_keyword(env.rollout_batch, "scenario", unknown=True) else {}
            played = env.rollout_batch(tables, seed=seed, **keywords)
        else:
            played = Episodes.stack([rollout(env, perception, t, codec, seed=seed, options={"scenario": 0},
                                             max_steps=steps) for t in tables])
    with _contract(name, " in credit"):
        values = env.credit(played)
        if values is not None:
            check_credit(values, len(tables), layout.entries, name)


def check_pictures(env: Any, episode: Any, *, seed: int = 0) -> None:
    """``render()`` after ``reset``, ``replay_moments(episode)`` and ``draw([episode], path)``, where the
    game has them."""
    from gaframe.tools.replay import checked_moments, rendered  # the checks gaframe replay makes

    name = type(env).__name__
    if hasattr(env, "render"):
        with _contract(name, " in reset"):
            env.reset(seed=seed, options={"scenario": 0})
        with _contract(name):
            try:
                rendered(env, name)
            except PluginError:
                raise
            except GaframeError:  # a documented refusal (a Gymnasium env made without render_mode='rgb_array')
                pass
    if hasattr(env, "replay_moments"):
        with _contract(name):
            checked_moments(env, episode, name)
    if hasattr(env, "draw"):
        import tempfile
        from pathlib import Path

        with tempfile.TemporaryDirectory() as folder:
            path = Path(folder) / "elitist.png"
            with _contract(name, " in draw"):  # as a run calls it: envs[i] played episodes[i], where it takes envs
                if takes_keyword(env.draw, "envs", unknown=True):
                    env.draw([episode], path, envs=[env])
                else:
                    env.draw([episode], path)
            if not path.is_file() or not path.stat().st_size:
                _fail(name, "draw(episodes, path) wrote nothing at path; it must write the picture there (a PNG)")


def check_batch(env: Any, perception: Any, codec: Any, *, layout: TableLayout, seeds: Sequence[int] = (0,),
                deterministic: bool = True, tables: int = 8, steps: int = 1_000_000) -> None:
    """The batch path returns the reference path's columns (and, deterministic, its values).

    A batch path that computes each table's expected episode (``batch_exact``) is held to the
    reference path's values where the game is deterministic, and otherwise to the mean of many
    sampled reference episodes (:func:`check_exact_batch`)."""
    name = type(env).__name__
    population = layout.decode(layout.random(tables, np.random.default_rng(1)))
    if getattr(env, "batch_exact", False) is True:
        check_exact_batch(env, perception, codec, population, layout=layout, deterministic=deterministic,
                          steps=steps)
        return
    for scenario in range(int(getattr(env, "scenarios", 1))):
        keywords = {"scenario": scenario} if takes_keyword(env.rollout_batch, "scenario", unknown=True) else {}
        batches, references = [], []
        for seed in seeds[:1] if deterministic else seeds:
            with _contract(name, " in rollout_batch", names=_names(env, perception, codec)):
                batch = env.rollout_batch(population, seed=seed, **keywords)
                contract.check_episodes(batch, tables, layout.entries)
                reference = Episodes.stack([rollout(env, perception, t, codec, seed=seed,
                                                    options={"scenario": scenario}, max_steps=steps)
                                            for t in population])
            if deterministic:
                check_same_episodes(batch, reference, name=name, scenario=scenario)
            elif set(batch.info) != set(reference.info):
                _fail(name, f"rollout_batch info columns {sorted(batch.info)} differ from the reference path's "
                            f"{sorted(reference.info)} (scenario {scenario})")
            batches.append(batch)
            references.append(reference)
        if not deterministic:
            check_same_distribution(batches, references, name=name, scenario=scenario)


def check_exact_batch(env: Any, perception: Any, codec: Any, population: np.ndarray, *, layout: TableLayout,
                      deterministic: bool, steps: int = 1_000_000, episodes: int = 200, z: float = 6.0) -> None:
    """An exact batch path's expectations: on a deterministic game the reference path's episode (``steps``,
    ``reward``, ``terminated``, ``truncated``, ``visited``); on any other, each table's expected return within
    ``z`` standard errors of the mean over ``episodes`` sampled reference episodes."""
    name = type(env).__name__
    with _contract(name, " in rollout_batch", names=_names(env, perception, codec)):
        batch = env.rollout_batch(population, seed=0)
        contract.check_episodes(batch, len(population), layout.entries)
    for t, table in enumerate(population):
        with _contract(name, "", names=_names(env, perception, codec)):
            played = [rollout(env, perception, table, codec, seed=seed, max_steps=steps)
                      for seed in range(1 if deterministic else episodes)]
        if deterministic:
            for column in ("steps", "reward", "terminated", "truncated", "visited"):
                _same(name, column, getattr(batch, column)[t:t + 1], getattr(Episodes.stack(played), column), 0)
            continue
        returns = np.array([e.reward for e in played], dtype=float)
        gap = abs(float(batch.reward[t]) - returns.mean())
        error = float(returns.std(ddof=1) / np.sqrt(len(returns)))
        if gap > 1e-9 and gap > z * error:
            _fail(name, f"rollout_batch (exact) gives table {t} an expected return of {float(batch.reward[t]):.4g}, "
                        f"but {len(returns)} episodes of the reference path average {returns.mean():.4g}")


def check_same_distribution(batches: Sequence[Episodes], references: Sequence[Episodes], *,
                            name: str = "batch path", scenario: int = 0, z: float = 6.0) -> None:
    """A random game's batch path plays as its reference path does, on average.

    Its episodes need not equal the reference path's draw for draw, but the same tables must
    fare alike: for ``reward``, ``steps`` and every numeric info column, the two paths' means
    over all the episodes must not differ by more than ``z`` standard errors (and by more than
    1e-9). At ``z = 6`` a correct game fails this by chance almost never (and, the seeds being
    fixed, then always the same way); a batch path that reports every episode won fails it.
    """
    def columns(episodes: Sequence[Episodes]) -> dict[str, np.ndarray]:
        out = {"reward": np.concatenate([np.asarray(e.reward, float) for e in episodes]),
               "steps": np.concatenate([np.asarray(e.steps, float) for e in episodes])}
        for key in episodes[0].info:
            values = [np.asarray(e.info[key]) for e in episodes]
            if all(v.ndim == 1 and v.dtype.kind in "biuf" for v in values):
                out[f"info[{key!r}]"] = np.concatenate(values).astype(float)
        return out

    batch, reference = columns(batches), columns(references)
    for column, a in batch.items():
        b = reference.get(column)
        if b is None or len(a) < 2 or len(b) < 2 or not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
            continue
        gap = abs(a.mean() - b.mean())
        error = float(np.sqrt(a.var(ddof=1) / len(a) + b.var(ddof=1) / len(b)))
        if gap > 1e-9 and gap > z * error:
            _fail(name, f"rollout_batch {column} averages {a.mean():.4g} over {len(a)} episodes, the reference "
                        f"path's {b.mean():.4g} for the same tables and seeds (scenario {scenario}): a random game's "
                        f"batch path must play as reset/step do, if not draw for draw")


def _names(env: Any, perception: Any, codec: Any) -> dict[str, str]:
    """The class names a failure while playing is reported under, by component kind."""
    return {"environment": type(env).__name__, "perception": type(perception).__name__,
            "codec": type(codec).__name__}


def check_same_episodes(batch: Episodes, reference: Episodes, *, name: str = "batch path",
                        scenario: int = 0) -> None:
    """A batch path's episodes equal the reference path's: the same columns, the same values.

    ``steps``, ``terminated``, ``truncated``, ``visited`` and every non-float info column
    exactly (and of the same dtype kind), ``reward`` and float columns to within 1e-9.
    """
    if set(batch.info) != set(reference.info):
        _fail(name, f"rollout_batch info columns {sorted(batch.info)} differ from the reference path's "
                    f"{sorted(reference.info)} (scenario {scenario})")
    for column in ("steps", "reward", "terminated", "truncated", "visited"):
        _same(name, column, getattr(batch, column), getattr(reference, column), scenario)
    for key in batch.info:
        _same(name, f"info[{key!r}]", batch.info[key], reference.info[key], scenario)


def _same(env: str, column: str, batch: Any, reference: Any, scenario: int) -> None:
    a, b = np.asarray(batch), np.asarray(reference)
    if a.dtype.kind == "f" or b.dtype.kind == "f":
        equal = a.shape == b.shape and np.allclose(a.astype(float), b.astype(float), rtol=1e-9, atol=1e-9)
    else:
        if a.dtype.kind != b.dtype.kind and {a.dtype.kind, b.dtype.kind} - {"i", "u"}:
            _fail(env, f"rollout_batch {column} is {a.dtype}, the reference path's {b.dtype} (scenario {scenario})")
        equal = a.shape == b.shape and np.array_equal(a, b)
    if not equal:
        rows = np.flatnonzero(a != b) if a.shape == b.shape and a.ndim == 1 else []
        where = f" (first at table {int(rows[0])}: {a[rows[0]].item()!r} vs {b[rows[0]].item()!r})" if len(rows) else ""
        _fail(env, f"rollout_batch {column} differs from the reference path's, scenario {scenario}{where}")


def check_fitness(fitness: Any, episodes: Episodes) -> None:
    """One finite value in [0, 1] per episode, and the episodes left as they were."""
    name = type(fitness).__name__
    before = episodes.reward.copy(), episodes.steps.copy()
    try:
        with np.errstate(all="ignore"):  # a 0/0 is reported as the fitness's NaN below, as a run reports it
            values = fitness(episodes)
    except (PluginError, AssertionError):
        raise
    except Exception as exc:  # noqa: BLE001 - what a run says of it, with the info columns there are
        _fail(name, contract.fitness_raised(exc, episodes).message)
    with _contract(name):
        contract.check_fitness(values, len(episodes))
    if not (np.array_equal(before[0], episodes.reward) and np.array_equal(before[1], episodes.steps)):
        _fail(name, "changed the episodes it was given; a fitness must only read them")


def check_selection(selection: Any, *, population: int = 50, seed: int = 0) -> None:
    """Valid indices, the requested count, determinism per seed, and a preference for the fitter."""
    name = type(selection).__name__
    fitness = np.linspace(0.0, 1.0, population)
    kept = fitness.copy()
    with _contract(name):
        picks = contract.check_parents(selection(fitness, 4000, np.random.default_rng(seed)), 4000, population)
        few = contract.check_parents(selection(fitness, 3, np.random.default_rng(seed)), 3, population)
        flat = contract.check_parents(selection(np.zeros(population), 100, np.random.default_rng(seed)), 100,
                                      population)
    del few, flat
    if not np.array_equal(fitness, kept):
        _fail(name, "changed the fitness array it was given")
    again = np.asarray(selection(fitness, 4000, np.random.default_rng(seed)))
    if not np.array_equal(picks, again):
        _fail(name, "the same generator state must give the same parents")
    if not fitness[picks].mean() > fitness.mean():
        _fail(name, f"selected mean fitness {fitness[picks].mean():.3f} is not above the population's "
                    f"{fitness.mean():.3f}: selection must prefer the fitter")


def check_crossover(crossover: Any, *, length: int = 64, pairs: int = 200, seed: int = 0) -> None:
    """A boolean swap mask of the parents' shape, deterministic per seed, that swaps something."""
    name = type(crossover).__name__
    rng = np.random.default_rng(seed)
    a = rng.integers(0, 2, size=(pairs, length), dtype=np.uint8)
    b = rng.integers(0, 2, size=(pairs, length), dtype=np.uint8)
    a0, b0 = a.copy(), b.copy()
    with _contract(name):
        mask = contract.check_mask(crossover(a, b, np.random.default_rng(seed)), a.shape)
        contract.check_mask(crossover(a[:1, :2], b[:1, :2], np.random.default_rng(seed)), (1, 2))
    if not (np.array_equal(a, a0) and np.array_equal(b, b0)):
        _fail(name, "changed the parents it was given; a crossover returns a mask and leaves them alone")
    if not np.array_equal(mask, np.asarray(crossover(a, b, np.random.default_rng(seed)))):
        _fail(name, "the same generator state must give the same mask")
    if not mask.any() or mask.all():
        _fail(name, f"in {pairs} pairs the mask swapped {'nothing' if not mask.any() else 'everything'}")


def check_mutation(mutation: Any, *, layout: TableLayout | None = None, rate: float = 0.05, seed: int = 0) -> None:
    """A uint8 0/1 copy of the input's shape, the input untouched, rate 0 changing nothing."""
    name = type(mutation).__name__
    layout = layout or TableLayout(6, 2, 1)
    genomes = layout.random(100, np.random.default_rng(seed))
    given = genomes.copy()
    with _contract(name):
        out = contract.check_mutated(mutation(given, rate, np.random.default_rng(seed), layout), given)
    if not np.array_equal(given, genomes):
        _fail(name, "changed the genomes it was given (mutated in place); it must return a mutated copy")
    if np.array_equal(out, genomes):
        _fail(name, f"rate {rate} changed no bit of 100 genomes")
    if not np.array_equal(mutation(genomes.copy(), 0.0, np.random.default_rng(seed), layout), genomes):
        _fail(name, "rate 0 must change nothing")
    if not np.array_equal(out, mutation(genomes.copy(), rate, np.random.default_rng(seed), layout)):
        _fail(name, "the same generator state must give the same mutants")


def check_engine(build: Any, *, layout: TableLayout | None = None, population: int = 20, seed: int = 0) -> None:
    """ask/tell by the contract, deterministic per seed, and state() -> restore() continuing exactly.

    ``build(setup)`` makes an engine from a ``gaframe.EngineSetup`` (an engine class
    that takes ``setup`` is such a callable).
    """
    from gaframe.contract.protocols import EngineSetup

    layout = layout or TableLayout(4, 2, 2)

    def setup(rng_seed: int) -> EngineSetup:
        return EngineSetup(layout=layout, population=population, selection=_uniform_selection,
                           crossover=_one_point, mutation=_bitflip, crossover_rate=0.9, mutation_rate=0.05,
                           elitism=1, rng=np.random.default_rng(rng_seed))

    def play(engine: Any, generations: int) -> list[np.ndarray]:
        seen = []
        for g in range(generations):
            with _contract(name):
                genomes = contract.check_genomes(engine.ask(), population, layout.genome_length)
            seen.append(genomes.copy())
            _told(engine, genomes, np.linspace(0, 1, population)[::-1] if g % 2 else np.linspace(0, 1, population),
                  layout, name)
        return seen

    first = build(setup(seed))
    name = type(first).__name__
    if getattr(first, "generation", None) != 0:
        _fail(name, f"a new engine's generation must be 0, got {getattr(first, 'generation', None)!r}")
    a = play(first, 3)
    if first.generation != 3:
        _fail(name, f"after 3 tell() calls generation must be 3, got {first.generation!r}")
    b = play(build(setup(seed)), 3)
    if not all(np.array_equal(x, y) for x, y in zip(a, b)):
        _fail(name, "the same setup and seed must give the same populations")
    if getattr(first, "fresh_arrays", False) is True:
        _check_fresh_arrays(build(setup(seed)), name, population)
    state = first.state()
    arrays = {k: v for k, v in state.items() if isinstance(v, np.ndarray)}
    try:
        json.dumps({k: v for k, v in state.items() if k not in arrays})
    except TypeError as exc:
        _fail(name, f"state() must hold numpy arrays and JSON values only, so a checkpoint needs no pickle ({exc})")
    other = build(setup(seed + 1))
    other.restore(json.loads(json.dumps({k: v for k, v in state.items() if k not in arrays})) | arrays)
    if other.generation != first.generation or not np.array_equal(other.ask(), first.ask()):
        _fail(name, "restore(state()) must continue exactly: same generation and population")
    if not np.array_equal(play(other, 2)[-1], play(first, 2)[-1]):
        _fail(name, "an engine restored from state() must breed the same populations as the original")


def _told(engine: Any, genomes: np.ndarray, fitness: np.ndarray, layout: Any, name: str) -> None:
    """tell() as the kernel calls it: an engine that ``wants`` more first observes an Outcome of these genomes
    (behaviour: the share of set bits in each half of the genome, two numbers in [0, 1]; usage: the genome's
    bits as far as there are entries; info: a column of the fitness; credit: each entry's first bit, NaN at
    every third entry)."""
    from gaframe.contract.outcome import Outcome, engine_wants

    try:
        wants = engine_wants(engine, name)
    except PluginError as exc:
        _fail(name, exc.message)
    if wants:
        bits = np.asarray(genomes, dtype=np.float64)
        entries = getattr(layout, "entries", None)
        usage = bits[:, :entries] if entries and bits.shape[1] >= entries else bits
        half = max(1, bits.shape[1] // 2)
        behaviour = np.column_stack([bits[:, :half].mean(axis=1), bits[:, half:].mean(axis=1)
                                     if bits.shape[1] > half else bits[:, :half].mean(axis=1)])
        credit = None
        if "credit" in wants and entries:
            credit = bits[:, ::bits.shape[1] // entries][:, :entries].copy()
            credit[:, ::3] = np.nan
        engine.observe(Outcome(behaviour=behaviour if "behaviour" in wants else None,
                               usage=usage if "usage" in wants else None,
                               info={"score": np.asarray(fitness, dtype=np.float64)} if "info" in wants else {},
                               credit=credit))
    engine.tell(fitness)
    if callable(getattr(engine, "curves", None)):  # its own curves, as the kernel reads them after each tell
        from gaframe.contract.outcome import check_curves

        try:
            check_curves(engine.curves(), name)
        except PluginError as exc:
            _fail(name, exc.message)


def _check_fresh_arrays(engine: Any, name: str, population: int) -> None:
    """An engine declaring ``fresh_arrays``: no array ask() or state() hands out changes afterwards."""
    handed: list[tuple[str, np.ndarray, np.ndarray]] = []
    for g in range(4):
        arrays = [(f"ask() of generation {g}", engine.ask())]
        arrays += [(f"state()[{k!r}] of generation {g}", v) for k, v in engine.state().items()
                   if isinstance(v, np.ndarray)]
        handed += [(what, array, array.copy()) for what, array in arrays]
        _told(engine, arrays[0][1], np.linspace(0, 1, population)[::-1] if g % 2 else np.linspace(0, 1, population),
              engine.layout if hasattr(engine, "layout") else None, name)
    for what, array, copy in handed:
        if not np.array_equal(array, copy, equal_nan=array.dtype.kind in "fc"):  # NaN: an unknown credit
            _fail(name, f"declares fresh_arrays, but {what} was changed after it was handed out")


def _uniform_selection(fitness: np.ndarray, count: int, rng: np.random.Generator) -> np.ndarray:
    entrants = rng.integers(0, len(fitness), size=(count, 2))
    return entrants[np.arange(count), np.argmax(fitness[entrants], axis=1)]


def _one_point(a: np.ndarray, b: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    return np.arange(a.shape[1]) >= rng.integers(1, max(a.shape[1], 2), size=len(a))[:, None]


def _bitflip(genomes: np.ndarray, rate: float, rng: np.random.Generator, layout: Any = None) -> np.ndarray:
    return genomes ^ (rng.random(genomes.shape) < rate).astype(np.uint8)


def check_evaluator(evaluator: Any, problem: Any, *, population: int = 12, seed: int = 0) -> None:
    """The same fitness as the kernel's serial evaluation, however the population is split."""
    name = type(evaluator).__name__
    task = problem.build()
    genomes = task.layout.random(population, np.random.default_rng(seed))
    for other in (7, 8, 9):  # the seed is honoured: each gives the serial evaluation's fitness
        got = np.asarray(evaluator.evaluate(genomes, other))
        with _contract(name):
            contract.check_fitness(got, population)
        if not np.array_equal(got, task.evaluate(genomes, other)):
            _fail(name, f"evaluate(genomes, {other}) differs from the serial evaluation of the same genomes "
                        f"and seed")
    want = task.evaluate(genomes, 7)
    part = np.asarray(evaluator.evaluate(genomes[:5], 7))
    if not np.array_equal(part, want[:5]):
        _fail(name, "a genome's fitness must not depend on which other genomes are evaluated with it")


def check_plugin(kind: str, name: str, *, env: str | None = None, env_options: dict[str, Any] | None = None,
                 options_of: dict[str, dict[str, Any]] | None = None, **options: Any) -> None:
    """Build the registered component ``name`` of ``kind`` as a run would, and check it.

    ``options`` are the component's options (for a game, ``env_options`` are too);
    ``options_of`` gives the other components theirs, by kind, as ``--set KIND.KEY=V`` does
    (``options_of={"fitness": {"high": 1}}``). A perception, codec or fitness is also
    played on a game: ``env`` (with ``env_options``), by default the first game it
    declares it is made for (else the first installed game, for a fitness or an evaluator). Every failure is an
    ``AssertionError`` that names the component as a run would: name, distribution,
    version, and, for a name that is not registered, the problems its plugin had loading.
    """
    from gaframe.contract.errors import GaframeError
    from gaframe.runtime.registry import get_registry

    registry = get_registry()
    try:
        label = registry.label(kind, name)
        labels: dict[str, str] = {}
        _check_plugin(registry, kind, name, env, options, dict(env_options or {}), labels,
                      {k: dict(v) for k, v in (options_of or {}).items()})
    except AssertionError as exc:
        message = str(exc)
        head, sep, rest = message.partition(": ")
        if sep and " " not in head:  # "ClassName: ..." -> that component's registered name and distribution
            label, message = labels.get(head, label), rest
        raise AssertionError(f"{label}: {message}") from None
    except GaframeError as exc:  # PluginError included: what a run would print, as a test failure
        problems = "; ".join(f"{f.plugin} ({f.provider}): {f.reason}" for f in registry.failures)
        extra = f" [load problems: {problems}]" if problems and "unknown" in str(exc) else ""
        raise AssertionError(f"{exc}{extra}") from None


def _labelled(task: Any, labels: dict[str, str]) -> None:
    """Class name -> how a run names that component, for each component of the built task."""
    for kind, component in (("environment", task.envs[0]), ("perception", task.perception),
                            ("codec", task.codec), ("fitness", task.fitness)):
        labels.setdefault(type(component).__name__, task.who(kind))


def _check_plugin(registry: Any, kind: str, name: str, env: str | None, options: dict[str, Any],
                  env_options: dict[str, Any], labels: dict[str, str], others: dict[str, dict[str, Any]]) -> None:
    from gaframe.runtime.compose import check_pairing, create_engine
    from gaframe.runtime.config import RunConfig
    from gaframe.runtime.problem import Problem

    spec = registry.spec(kind, name)
    if kind == "environment":
        config = RunConfig(env=name, evaluator="serial",
                           options={**others, "env": {**env_options, **options}}).resolved(registry)
        check_pairing(config, registry)  # its default perception, codec and fitness are made for it
        task = Problem.of(config, registry).build()
        _labelled(task, labels)
        for i, scenario_env in enumerate(task.envs):  # the pictures once: they cost more than the episodes
            # an exact batch path makes the task deterministic; its reset/step keep the game's own randomness
            played = bool(getattr(scenario_env, "deterministic", False)) if task.exact else task.deterministic
            check_environment(scenario_env, task.perception, task.codec, deterministic=played,
                              series_length=task.layout.m, pictures=i == 0)
        return
    if kind in ("perception", "codec", "fitness", "evaluator"):
        declared = getattr(spec, "environments", ())
        installed = registry.names("environment")
        # an evaluator is checked best on a game that is not deterministic: only there does a
        # seed it ignores, or passes wrongly to its workers, change the fitness
        noisy = [e for e in installed if not registry.spec("environment", e).deterministic]
        fallback = (noisy or installed)[0] if installed and kind in ("fitness", "evaluator") else None
        env = env or (declared[0] if declared else fallback)
    if kind in ("perception", "codec", "fitness") and env is not None:
        settings = {kind: name, "options": {**others, kind: options, "env": env_options}}
        config = RunConfig(env=env, evaluator="serial", **settings).resolved(registry)
        check_pairing(config, registry)
        task = Problem.of(config, registry).build()
        _labelled(task, labels)
        (check_perception if kind == "perception" else check_codec if kind == "codec" else lambda _: None)(
            getattr(task, kind))
        if kind == "fitness":
            tables = task.layout.decode(task.layout.random(8, np.random.default_rng(0)))
            for scenario, seed in task.seeds(0):
                with _contract(name):
                    episodes = task.episodes(tables, seed, scenario)
                check_fitness(task.fitness, episodes)
            return
        for scenario_env in task.envs:  # whole episodes: every code the perception gives is checked
            check_environment(scenario_env, task.perception, task.codec, deterministic=False,
                              series_length=task.layout.m, seeds=(0, 1), pictures=False)
        return
    if kind in ("perception", "codec", "selection", "crossover", "mutation"):
        component = registry.create(kind, name, options)
        checks = {"perception": check_perception, "codec": check_codec, "selection": check_selection,
                  "crossover": check_crossover, "mutation": check_mutation}
        checks[kind](component)
        return
    if kind == "engine":
        check_engine(lambda setup: create_engine(registry, name, options, setup))
        return
    if kind == "evaluator":
        if env is None:
            raise AssertionError(f"no environment installed to check evaluator {name!r} on")
        problem = Problem.of(RunConfig(env=env, evaluator="serial", options={"env": env_options}).resolved(registry),
                             registry)
        evaluator = registry.create("evaluator", name, options, problem=problem)
        try:
            check_evaluator(evaluator, problem)
        finally:
            evaluator.close()
        return
    raise ValueError(f"no conformance check for kind {kind!r}")
