"""Conformance checks a plugin author calls in one line from their own tests.

Like Gymnasium's ``check_env``: each check raises ``AssertionError`` with a
message that says what the component did wrong, and returns quietly when it
conforms::

    from gaframe.testing import check_environment
    def test_my_game():
        check_environment(MyGame(), MyPerception(), MyCodec())

``check_plugin("environment", "mygame")`` checks a registered component by name,
building it (and its defaults) as a run would.
"""

from __future__ import annotations

import contextlib
import io
from dataclasses import dataclass
from typing import Any, Iterator

import numpy as np

from gaframe.rollout import Episodes, rollout
from gaframe.table import TableLayout


def _fail(what: str, message: str) -> None:
    raise AssertionError(f"{what}: {message}")


def check_perception(perception: Any, observations: list[Any] = ()) -> None:
    """``n`` is a small int and every observation maps to an int code in [0, 2**n)."""
    name = type(perception).__name__
    n = getattr(perception, "n", None)
    if not isinstance(n, (int, np.integer)) or not 0 <= n <= 30:
        _fail(name, f"n must be an integer in [0, 30], got {n!r}")
    for obs in observations:
        code = perception(obs)
        if not isinstance(code, (int, np.integer)) or not 0 <= code < (1 << n):
            _fail(name, f"perception code must be an int in [0, {1 << n}), got {code!r}")
    describe = getattr(perception, "describe", None)
    if describe is not None:
        for code in range(min(1 << n, 64)):
            if not isinstance(describe(code), str):
                _fail(name, f"describe({code}) must return a str")


def check_codec(codec: Any) -> None:
    """``k`` >= 1, ``names`` names all 2**k codes, and every code decodes."""
    name = type(codec).__name__
    k = getattr(codec, "k", None)
    if not isinstance(k, (int, np.integer)) or not 1 <= k <= 16:
        _fail(name, f"k must be an integer in [1, 16], got {k!r}")
    names = list(getattr(codec, "names", []))
    if len(names) != 1 << k or not all(isinstance(x, str) and x for x in names):
        _fail(name, f"names must hold {1 << k} non-empty strings, one per code, got {names!r}")
    for code in range(1 << k):
        codec.decode(code)


def check_environment(env: Any, perception: Any, codec: Any, *, seed: int = 0, steps: int = 200) -> None:
    """Gymnasium signatures, codes in range, and the same seed giving the same episode."""
    name = type(env).__name__
    check_codec(codec)
    out = env.reset(seed=seed)
    if not (isinstance(out, tuple) and len(out) == 2 and isinstance(out[1], dict)):
        _fail(name, "reset(seed=...) must return (observation, info dict)")
    check_perception(perception, [out[0]])
    out = env.step(codec.decode(0))
    if not (isinstance(out, tuple) and len(out) == 5 and isinstance(out[4], dict)):
        _fail(name, "step(action) must return (obs, reward, terminated, truncated, info dict)")
    layout = TableLayout(perception.n, codec.k, 1)
    table = layout.decode(layout.random(1, np.random.default_rng(seed))[0])
    runs = [rollout(env, perception, table, codec, seed=seed, record=True, max_steps=steps) for _ in range(2)]
    a, b = ([(sorted(t.items())) for t in r.trace] for r in runs)
    if repr(a) != repr(b) or runs[0].reward != runs[1].reward:
        _fail(name, "two episodes with the same seed and table differ: the game must be deterministic per seed")
    scenarios = getattr(env, "scenarios", 1)
    if not isinstance(scenarios, (int, np.integer)) or scenarios < 1:
        _fail(name, f"scenarios must be an integer >= 1, got {scenarios!r}")
    if getattr(env, "aggregate", "mean") not in ("mean", "min"):
        _fail(name, "aggregate must be 'mean' or 'min'")


def check_fitness(fitness: Any, episodes: Episodes) -> None:
    """One finite value in [0, 1] per episode."""
    name = type(fitness).__name__
    values = np.asarray(fitness(episodes), dtype=np.float64)
    if values.shape != (len(episodes),):
        _fail(name, f"must return one value per episode: shape ({len(episodes)},), got {values.shape}")
    if not np.all(np.isfinite(values)) or values.min() < 0 or values.max() > 1:
        _fail(name, f"values must lie in [0, 1], got [{values.min()}, {values.max()}]")


def check_selection(selection: Any, *, population: int = 50, seed: int = 0) -> None:
    """Valid indices, the requested count, determinism per seed, and a preference for the fitter."""
    name = type(selection).__name__
    fitness = np.linspace(0.0, 1.0, population)
    picks = np.asarray(selection(fitness, 4000, np.random.default_rng(seed)))
    if picks.shape != (4000,) or not np.issubdtype(picks.dtype, np.integer):
        _fail(name, f"must return an integer array of the requested count, got {picks.dtype} {picks.shape}")
    if picks.min() < 0 or picks.max() >= population:
        _fail(name, "returned an index outside the population")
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
    mask = np.asarray(crossover(a, b, np.random.default_rng(seed)))
    if mask.shape != a.shape or mask.dtype != bool:
        _fail(name, f"must return a bool swap mask of shape {a.shape}, got {mask.dtype} {mask.shape}")
    if not np.array_equal(mask, np.asarray(crossover(a, b, np.random.default_rng(seed)))):
        _fail(name, "the same generator state must give the same mask")
    if not mask.any() or mask.all():
        _fail(name, f"in {pairs} pairs the mask swapped {'nothing' if not mask.any() else 'everything'}")


def check_mutation(mutation: Any, *, layout: TableLayout | None = None, rate: float = 0.05, seed: int = 0) -> None:
    """Shape and dtype kept, 0/1 bits, rate 0 changes nothing, rate > 0 changes something."""
    name = type(mutation).__name__
    layout = layout or TableLayout(6, 2, 1)
    genomes = layout.random(100, np.random.default_rng(seed))
    out = mutation(genomes.copy(), rate, np.random.default_rng(seed), layout)
    if out.shape != genomes.shape or out.dtype != np.uint8 or not np.isin(out, (0, 1)).all():
        _fail(name, "must return a uint8 array of 0/1 bits of the input's shape")
    if np.array_equal(out, genomes):
        _fail(name, f"rate {rate} changed no bit of 100 genomes")
    if not np.array_equal(mutation(genomes.copy(), 0.0, np.random.default_rng(seed), layout), genomes):
        _fail(name, "rate 0 must change nothing")


def check_plugin(kind: str, name: str, **options: Any) -> None:
    """Build the registered component ``name`` of ``kind`` as a run would, and check it."""
    from gaframe.registry import get_registry

    registry = get_registry()
    if kind == "environment":
        spec = registry.spec("environment", name)
        env = registry.create("environment", name, {**spec.options, **options})
        check_environment(env, registry.create("perception", spec.perception),
                          registry.create("codec", spec.codec))
        return
    component = registry.create(kind, name, options)
    checks = {"perception": check_perception, "codec": check_codec, "selection": check_selection,
              "crossover": check_crossover, "mutation": check_mutation}
    if kind not in checks:
        raise ValueError(f"no conformance check for kind {kind!r}; kinds: {', '.join(checks)}")
    checks[kind](component)


@dataclass
class CliResult:
    """What a ``gaframe`` command did: exit status, stdout, stderr (unpacks as a tuple)."""

    code: int
    out: str
    err: str

    def __iter__(self) -> Iterator[Any]:
        return iter((self.code, self.out, self.err))


def invoke(*args: Any) -> CliResult:
    """Run ``gaframe ARGS...`` in this process, as the console script would, and capture it."""
    from gaframe.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            main([str(a) for a in args])
            code = 0
        except SystemExit as exc:
            code = int(exc.code or 0)
    return CliResult(code, out.getvalue(), err.getvalue())
