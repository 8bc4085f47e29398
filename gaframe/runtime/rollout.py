"""One episode: environment + perception + table + codec -> Episode.

The step loop here is plain Python over plain objects: no pluggy, no registry.
Codes are decoded to actions once per episode, not once per step; a table's entries are read as
the episode reaches them.
"""

from __future__ import annotations

import signal
import threading
import time
from contextlib import contextmanager
from typing import Any, Iterator, Mapping

import numpy as np

from gaframe.contract.checks import check_code, check_reset, raised, show, step_error
from gaframe.contract.episodes import Episode
from gaframe.contract.errors import GaframeError, PluginError
from gaframe.contract.protocols import ActionCodec, Environment, Perception


def rollout(
    env: Environment,
    perception: Perception,
    table: np.ndarray,
    codec: ActionCodec,
    *,
    seed: int | None = None,
    options: Mapping[str, Any] | None = None,
    record: bool = False,
    max_steps: int = 1_000_000,
    step_limit: int = 0,
    time_limit: float = 0.0,
) -> Episode:
    """Play one episode with ``table`` (shape (2**n, m) of action codes).

    At each decision the perception's code s selects entry s; its m actions
    are played in order, stopping early when the episode ends or when the
    environment's info says ``interrupt`` (a sub-goal reached, e.g. an item
    collected), then the environment is perceived again. Games bring their own step cap and
    report it as ``truncated``; ``max_steps`` truncates an episode the game did not end (the
    conformance kit's short look). ``step_limit`` and ``time_limit`` (seconds; 0: none) are the
    run's guard against a game that never ends an episode: reaching either is a
    :class:`~gaframe.errors.PluginError` naming the environment (a single ``step`` that never
    returns is stopped too, by :func:`alarm`, in a thread that can take signals).

    Every value the components hand back is checked as it arrives (a code
    outside ``[0, 2**n)``, a 4-tuple ``step``, a raised exception): the
    :class:`~gaframe.errors.PluginError` says which kind of component and what it gave.
    """
    try:
        actions = [codec.decode(c) for c in range(1 << codec.k)]
    except Exception as exc:  # noqa: BLE001 - a plugin's bug, reported as the codec's
        raise _raised("codec", exc, " in decode") from exc
    table = np.asarray(table)
    entries = len(table)
    rows: dict[int, list[int]] = {}  # an entry's codes, read when the episode first reaches it: a whole
    # table of 4096 entries is 0.5 ms as lists (1.5 ms as actions), most of them never read
    visited = np.zeros(entries, dtype=bool)
    try:
        out = env.reset(seed=seed, options=options)
    except Exception as exc:  # noqa: BLE001
        raise _raised("environment", exc, " in reset") from exc
    obs, info = check_reset(out)
    trace = [dict(info)] if record else []
    steps = decisions = 0
    total = 0.0
    terminated = truncated = False
    if step_limit:
        max_steps = min(max_steps, step_limit)
    deadline = time.monotonic() + time_limit if time_limit else 0.0
    while not (terminated or truncated) and steps < max_steps:
        if deadline and time.monotonic() > deadline:
            raise PluginError("environment", f"an episode did not end within {time_limit:g} s ({steps} steps); "
                                             f"a game must end its episodes (terminated or truncated); raise "
                                             f"the limit with --episode-seconds S, 0 for none")
        try:
            s = perception(obs)
        except Exception as exc:  # noqa: BLE001
            raise _raised("perception", exc, f" on observation {show(obs)}") from exc
        if s.__class__ is not int or not 0 <= s < entries:
            s = check_code(s, entries, obs)
        visited[s] = True
        decisions += 1
        codes = rows.get(s)
        if codes is None:
            codes = rows[s] = table[s].tolist()
        for code in codes:
            action = actions[code]
            try:
                out = env.step(action)
            except Exception as exc:  # noqa: BLE001
                raise _raised("environment", exc, f" in step({action!r})") from exc
            try:
                obs, reward, terminated, truncated, info = out
                total += reward
            except (TypeError, ValueError):
                raise step_error(out) from None
            if info.__class__ is not dict and not isinstance(info, dict):
                raise step_error(out)
            steps += 1
            if record:
                trace.append(dict(info, code=s))
            if terminated or truncated or info.get("interrupt"):
                break
    if step_limit and steps >= step_limit and not (terminated or truncated):
        own = getattr(env, "cap_option", None)  # the game's own option that ends its episodes sooner
        also = f", or end the game's episodes sooner with --set {own}=N" if isinstance(own, str) and own else ""
        raise PluginError("environment", f"an episode did not end within {step_limit} steps; a game must end "
                                         f"its episodes (terminated or truncated); raise the limit with "
                                         f"--max-steps N{also}")
    return Episode(steps, float(total), bool(terminated), bool(truncated or not terminated),
                   dict(info), visited, decisions, trace)


class Overtime(BaseException):
    """Raised by :func:`alarm` inside a call that took too long (a BaseException, so a plugin's
    ``except Exception`` does not swallow it)."""


@contextmanager
def alarm(seconds: float, what: str) -> Iterator[None]:
    """Stop the block with a PluginError on ``what`` after ``seconds`` (0: never).

    Uses SIGALRM, so it works only in a main thread (a serial run, a process worker); in
    any other thread the block just runs (the per-step check in :func:`rollout` remains).
    """
    if not seconds or threading.current_thread() is not threading.main_thread() or not hasattr(signal, "SIGALRM"):
        yield
        return

    def overtime(signum: int, frame: Any) -> None:
        raise Overtime

    previous = signal.signal(signal.SIGALRM, overtime)
    try:
        try:
            signal.setitimer(signal.ITIMER_REAL, seconds)
            yield
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0)
    except Overtime:
        raise PluginError("environment", f"{what} did not return within {seconds:g} s; a game must end its "
                                         f"episodes (terminated or truncated); raise the limit with "
                                         f"--episode-seconds S, 0 for none") from None
    finally:
        signal.signal(signal.SIGALRM, previous)


def _raised(kind: str, exc: BaseException, during: str) -> PluginError:
    if isinstance(exc, GaframeError):
        return exc  # already one line that says what is wrong
    return raised(kind, exc, during)
