"""The nibble game, played correctly, and the broken variants of it.

Each step the game shows a 4-bit code (0..15); the right answer is the code mod 4.
An episode opens on code 0 (so a perception that mishandles 0 fails on its first
decision), then the codes are random, drawn from reset's seed: an episode depends on
its seed (``deterministic=False``) and is repeatable per seed.
"""

from __future__ import annotations

import numpy as np

from gaframe import Episodes, rollout


class Nibble:
    """The game as it should be."""

    def __init__(self, length: int = 8):
        self.length = length

    def reset(self, *, seed=None, options=None):
        self.rng = np.random.default_rng(seed)
        self.t = 0
        self.code = 0
        return self.code, {"t": 0}

    def step(self, action):
        reward = float(action == self.code % 4)
        self.t += 1
        self.code = int(self.rng.integers(0, 16))
        return self.code, reward, self.t >= self.length, False, {"t": self.t}


class NibbleCode:
    """The code shown is the perception's code: n = 4."""

    n = 4

    def __call__(self, observation):
        return int(observation)

    def describe(self, code):
        return f"code {code}"


class NibbleAnswers:
    k = 2
    names = ("zero", "one", "two", "three")

    def decode(self, code):
        return int(code)

    def describe_series(self, codes):
        """The answers joined by "-"; it relies on the documented contract that ``codes`` are Python ints."""
        if not all(type(c) is int for c in codes):
            raise TypeError(f"codes must be Python ints, got {[type(c).__name__ for c in codes]}")
        return "-".join(self.names[c] for c in codes)


class NibbleScore:
    """The share of right answers."""

    def __call__(self, episodes):
        return episodes.reward / np.maximum(episodes.steps, 1)


# -- broken games ---------------------------------------------------------------------------
class OldGymStep(Nibble):
    """Mistake: step returns old gym's 4-tuple (obs, reward, done, info)."""

    def step(self, action):
        obs, reward, terminated, truncated, info = super().step(action)
        return obs, reward, terminated or truncated, info


class OldGymReset(Nibble):
    """Mistake: reset returns only the observation, as old gym did."""

    def reset(self, *, seed=None, options=None):
        obs, _info = super().reset(seed=seed, options=options)
        return obs


class FalselyDeterministic(Nibble):
    """Mistake: registered with ``deterministic=True``, but its episodes come from the seed."""


class NeverEnds(Nibble):
    """Mistake: an episode never ends (no terminated, no truncated)."""

    def step(self, action):
        obs, reward, _terminated, _truncated, info = super().step(action)
        return obs, reward, False, False, info


class HangsInStep(Nibble):
    """Mistake: a step that never returns, for a table that answers code 5 with 'three'."""

    def step(self, action):
        if self.code == 5 and action == 3:
            while True:  # an endless loop in the game's own code
                pass
        return super().step(action)


class RaisesMidEpisode(Nibble):
    """Mistake: a bug on the third step of an episode, for a table that answers code 9 with 'one'."""

    def step(self, action):
        if self.t >= 2 and self.code == 9 and action == 1:
            raise ZeroDivisionError("division by zero")
        return super().step(action)


class _Batched(Nibble):
    """A batch path that plays each table through the reference path (then breaks it)."""

    def supports_batch(self, perception, codec):
        return True

    def _played(self, tables, seed, scenario):
        return Episodes.stack([rollout(self, NibbleCode(), table, NibbleAnswers(), seed=seed,
                                       options={"scenario": scenario}) for table in tables])


class BatchInfoColumns(_Batched):
    """Mistake: rollout_batch names its info column ``time``; the reference path's is ``t``."""

    def rollout_batch(self, tables, *, seed, scenario):
        episodes = self._played(tables, seed, scenario)
        episodes.info = {"time": episodes.info["t"]}
        return episodes


class BatchShortRows(_Batched):
    """Mistake: rollout_batch drops the last table: one row fewer than the tables given."""

    def rollout_batch(self, tables, *, seed, scenario):
        return self._played(tables[:-1], seed, scenario)


class BatchPlaysItsOwn(_Batched):
    """Not a mistake of its own: a batch path that plays the tables with the game's own perception and
    codec, whatever the run chose (a compiled path does). The run's perception and codec are then first
    called by the reference episode the run plays after its first generation."""

    def rollout_batch(self, tables, *, seed, scenario):
        return self._played(tables, seed, scenario)


class RendersBadly(Nibble):
    """Mistake: render() raises (its canvas was never made); replay is the only caller."""

    def render(self):
        raise RuntimeError("no canvas")


class BatchSaysWon(_Batched):
    """Mistake: rollout_batch plays the tables, then reports every answer right (reward = steps)."""

    def rollout_batch(self, tables, *, seed, scenario):
        episodes = self._played(tables, seed, scenario)
        episodes.reward = episodes.steps.astype(np.float64)
        return episodes


class BatchHalfSteps(_Batched):
    """Mistake: rollout_batch counts steps in float arithmetic and adds half a step."""

    def rollout_batch(self, tables, *, seed, scenario):
        episodes = self._played(tables, seed, scenario)
        episodes.steps = episodes.steps + 0.5
        return episodes


class SupportsBatchRaises(_Batched):
    """Mistake: supports_batch raises (a bug in the check of which perception it plays)."""

    def supports_batch(self, perception, codec):
        return 1 / 0

    def rollout_batch(self, tables, *, seed, scenario):
        return self._played(tables, seed, scenario)


class NumpyRefuses(Nibble):
    """Mistake: reset asks numpy for an integer below ``length - 8``, which is 0 by default: numpy raises."""

    def reset(self, *, seed=None, options=None):
        out = super().reset(seed=seed, options=options)
        self.rng.integers(0, self.length - 8)  # ValueError: high <= 0, raised inside numpy's compiled code
        return out


class DrawsNothing(Nibble):
    """Mistake: draw() returns without writing the picture it was asked for."""

    def draw(self, episodes, path, envs=None):
        return None


class DrawsWithEnvs(Nibble):
    """Not a mistake: a draw that needs ``envs`` (a game of kernel scenarios is always given them)."""

    def draw(self, episodes, path, envs):
        assert len(envs) == len(episodes) and all(isinstance(e, Nibble) for e in envs)
        with open(path, "wb") as fh:
            fh.write(b"\x89PNG\r\n\x1a\n" + bytes(len(episodes)))
