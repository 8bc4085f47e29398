"""The checks on every value a plugin hands the kernel, made where the value enters.

Each check raises :class:`~gaframe.errors.PluginError` with what was wrong and
the offending value; the kernel adds which component (name, distribution,
version) produced it. The same functions back ``gaframe.testing``, so the
conformance kit and a run catch the same mistakes with the same words.

Checks on whole arrays are vectorized: a handful of numpy reductions per
generation, not per gene or per step.
"""

from __future__ import annotations

from typing import Any, Callable

import numpy as np

from gaframe.contract.errors import GaframeError, PluginError


def show(value: Any, limit: int = 60) -> str:
    """A short description of a value for an error message."""
    if isinstance(value, np.ndarray):
        article = "an" if str(value.dtype)[0] in "aeiou" else "a"
        return f"{article} {value.dtype} array of shape {value.shape}"
    text = repr(value)
    if len(text) > limit:
        text = text[: limit - 3] + "..."
    return f"{text} ({type(value).__name__})" if not isinstance(value, (int, float, str)) else text


# -- episodes -------------------------------------------------------------------------------
def check_code(code: Any, entries: int, observation: Any) -> int:
    """A perception code: an int (Python or numpy, not bool) in ``[0, entries)``."""
    if code.__class__ is not int:
        if isinstance(code, (bool, np.bool_)) or not isinstance(code, (int, np.integer)):
            raise PluginError("perception", f"must return an int code in [0, {entries}), got {show(code)} "
                                            f"for observation {show(observation)}")
        code = int(code)
    if not 0 <= code < entries:
        raise PluginError("perception", f"returned code {code} for observation {show(observation)}; codes "
                                        f"must lie in [0, {entries}) (n = {entries.bit_length() - 1} bits)")
    return code


def check_reset(out: Any) -> tuple[Any, dict]:
    if isinstance(out, tuple) and len(out) == 2 and isinstance(out[1], dict):
        return out
    hint = " (an old-gym reset that returns only the observation?)" if not isinstance(out, tuple) else ""
    raise PluginError("environment", f"reset(seed=..., options=...) must return (observation, info dict), "
                                     f"got {show(out)}{hint}")


def step_error(out: Any) -> PluginError:
    hint = ""
    if isinstance(out, tuple) and len(out) == 4:
        hint = "; that is old gym's (obs, reward, done, info): return terminated and truncated separately"
    return PluginError("environment", f"step(action) must return (observation, reward, terminated, truncated, "
                                      f"info dict), got {show(out, 80)}{hint}")


REQUIRED_COLUMNS = ("steps", "reward", "terminated", "truncated", "visited", "info")


def check_episodes(episodes: Any, count: int, entries: int) -> None:
    """What a batch path returns: an ``Episodes`` with ``count`` rows in every column."""
    from gaframe.contract.episodes import Episodes

    if not isinstance(episodes, Episodes):
        raise PluginError("environment", f"rollout_batch must return gaframe.Episodes, got {show(episodes)}")
    for name in ("steps", "reward", "terminated", "truncated"):
        column = np.asarray(getattr(episodes, name))
        if column.shape != (count,):
            raise PluginError("environment", f"rollout_batch: Episodes.{name} must have shape ({count},) for "
                                             f"{count} tables, got {show(column)}")
    steps = np.asarray(episodes.steps)
    if steps.dtype.kind not in "iu" and not (steps.dtype.kind == "f" and np.all(np.isfinite(steps))
                                             and np.all(steps == np.round(steps))) or np.any(steps < 0):
        raise PluginError("environment", f"rollout_batch: Episodes.steps must hold whole step counts >= 0, "
                                         f"got {show(steps)}")
    visited = np.asarray(episodes.visited)
    if visited.shape != (count, entries) or visited.dtype != bool:
        raise PluginError("environment", f"rollout_batch: Episodes.visited must be a bool array of shape "
                                         f"({count}, {entries}), got {show(visited)}")
    if not isinstance(episodes.info, dict):
        raise PluginError("environment", f"rollout_batch: Episodes.info must be a dict of columns, "
                                         f"got {show(episodes.info)}")
    for key, column in episodes.info.items():
        if len(np.asarray(column)) != count:
            raise PluginError("environment", f"rollout_batch: Episodes.info[{key!r}] must have one value per "
                                             f"table ({count}), got {show(np.asarray(column))}")


def check_fitness(values: Any, count: int) -> np.ndarray:
    """One finite number in [0, 1] per episode."""
    try:
        out = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError):
        raise PluginError("fitness", f"must return an array of numbers, got {show(values)}") from None
    if out.shape != (count,):
        raise PluginError("fitness", f"must return one value per episode, shape ({count},), got shape {out.shape}")
    if out.size and not (np.minimum.reduce(out) >= 0.0 and np.maximum.reduce(out) <= 1.0):  # NaN: both fail
        bad = ~((out >= 0.0) & (out <= 1.0))
        i = int(np.argmax(bad))
        raise PluginError("fitness", f"gave {float(out[i])!r} for episode {i} of {count}; "
                                     f"values must be finite numbers in [0, 1]")
    return out


# -- operators and engines ------------------------------------------------------------------
def check_parents(picks: Any, count: int, size: int) -> np.ndarray:
    out = np.asarray(picks)
    if out.shape != (count,) or not np.issubdtype(out.dtype, np.integer):
        raise PluginError("selection", f"must return {count} integer indices, got {show(out)}")
    if count and (out.min() < 0 or out.max() >= size):
        bad = out[(out < 0) | (out >= size)][0]
        raise PluginError("selection", f"returned index {int(bad)} outside the population [0, {size})")
    return out


def check_mask(mask: Any, shape: tuple[int, ...]) -> np.ndarray:
    out = np.asarray(mask)
    if out.shape != shape or out.dtype != bool:
        raise PluginError("crossover", f"must return a bool swap mask of shape {shape}, got {show(out)}")
    return out


def check_mutated(out: Any, genomes: np.ndarray) -> np.ndarray:
    if not isinstance(out, np.ndarray) or out.shape != genomes.shape or out.dtype != np.uint8:
        raise PluginError("mutation", f"must return a uint8 array of shape {genomes.shape}, got {show(out)}")
    if np.may_share_memory(out, genomes):
        raise PluginError("mutation", "returned its input array (mutated in place); it must return a mutated copy "
                                      "and leave the input unchanged")
    if out.size and out.max() > 1:
        raise PluginError("mutation", f"returned bit value {int(out.max())}; genomes hold only 0 and 1")
    return out


def check_genomes(genomes: Any, population: int, length: int, bits: bool = True) -> np.ndarray:
    """What an engine's ``ask()`` returns: ``population`` genomes of ``length`` 0/1 bits (uint8).
    ``bits=False``: the shape and dtype only (no pass over the genomes)."""
    if not isinstance(genomes, np.ndarray) or genomes.shape != (population, length) or genomes.dtype != np.uint8:
        raise PluginError("engine", f"ask() must return a uint8 array of shape ({population}, {length}), "
                                    f"got {show(genomes)}")
    if bits and genomes.size and genomes.max() > 1:
        raise PluginError("engine", f"ask() returned bit value {int(genomes.max())}; genomes hold only 0 and 1")
    return genomes


class Checked:
    """A selection, crossover or mutation whose every output is checked, named by ``who``.

    Attributes other than the call go to the wrapped component, so an engine
    may read its options (``selection.size``).
    """

    def __init__(self, component: Any, kind: str, who: str) -> None:
        self.component, self.kind, self.who = component, kind, who
        self._call: Callable[..., Any] = getattr(self, f"_{kind}")

    def __getattr__(self, name: str) -> Any:
        return getattr(self.component, name)

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        try:
            return self._call(*args, **kwargs)
        except PluginError as exc:
            raise exc.named(self.who) from exc.__cause__
        except GaframeError:
            raise  # the component's own one-line message about a user's choice
        except Exception as exc:  # noqa: BLE001 - a plugin's own bug, named as that plugin's
            raise raised(self.kind, exc).named(self.who) from exc

    def _selection(self, fitness: np.ndarray, count: int, rng: np.random.Generator) -> np.ndarray:
        return check_parents(self.component(fitness, count, rng), count, len(fitness))

    def _crossover(self, a: np.ndarray, b: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        return check_mask(self.component(a, b, rng), a.shape)

    def _mutation(self, genomes: np.ndarray, rate: float, rng: np.random.Generator, layout: Any) -> np.ndarray:
        return check_mutated(self.component(genomes, rate, rng, layout), genomes)


def raised(kind: str, exc: BaseException, during: str = "") -> PluginError:
    """A PluginError for an exception a component raised: its type, message and where.

    Where is the last line of the traceback outside the kernel, pluggy, numpy and the standard
    library: numpy's ``high <= 0`` is placed at the plugin's line that called numpy, wherever the
    plugin is installed. When that line is in code the component called rather than its own (a
    user's Gymnasium environment behind the bridge, pymunk), the component's last line follows:
    ``(at myworld.py:12, from bridge.py:224)``. Without such frames, the traceback's last line.
    """
    import os

    frames = []
    tb = exc.__traceback__
    while tb is not None:
        frames.append((os.path.abspath(tb.tb_frame.f_code.co_filename), tb.tb_lineno))
        tb = tb.tb_next
    outside = [f for f in frames if not _machinery(f[0])]
    where = ""
    if outside:
        home = os.path.join(os.path.dirname(outside[0][0]), "")
        own = [f for f in outside if f[0].startswith(home)]
        last = outside[-1]
        where = f" (at {os.path.basename(last[0])}:{last[1]}"
        if own and own[-1] != last:  # raised in code the component called (a user's Gymnasium env, pymunk)
            where += f", from {os.path.basename(own[-1][0])}:{own[-1][1]}"
        where += ")"
    elif frames:
        where = f" (at {os.path.basename(frames[-1][0])}:{frames[-1][1]})"
    error = PluginError(kind, f"raised {type(exc).__name__}: {exc}{during}{where}")
    error.__cause__ = exc
    return error


def fitness_raised(exc: BaseException, episodes: Any) -> PluginError:
    """What a fitness raised; a KeyError, with the info columns the episodes do have."""
    missing = f" (the episodes' info has {sorted(episodes.info)})" if isinstance(exc, KeyError) else ""
    return raised("fitness", exc, missing)


def _machinery(path: str) -> bool:
    """A frame of what calls a component or what it calls in turn: the kernel, pluggy, numpy, the
    standard library (its own folder, not the site-packages inside it) or compiled code."""
    import os
    import sysconfig

    import pluggy

    global _MACHINERY
    if _MACHINERY is None:
        folders = [os.path.dirname(os.path.abspath(m.__file__)) for m in (np, pluggy)]
        folders.append(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))  # gaframe/, every layer
        _MACHINERY = (tuple(os.path.join(f, "") for f in folders),
                      tuple(os.path.join(os.path.abspath(sysconfig.get_paths()[key]), "")
                            for key in ("stdlib", "platstdlib")))
    packages, stdlib = _MACHINERY
    if not path.endswith(".py") or path.startswith(packages):
        return True
    return path.startswith(stdlib) and not ({"site-packages", "dist-packages"} & set(path.split(os.sep)))


_MACHINERY: tuple[tuple[str, ...], tuple[str, ...]] | None = None
