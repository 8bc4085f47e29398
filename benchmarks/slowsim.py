"""A slow simulator, as a plugin module: every episode sleeps a fixed time (``benchmarks/dask_scale.py``).

It stands in for a simulator whose episode costs the same wall time whether or not a core is free (a
remote robot, a licensed physics engine, a GPU queue): ``sleep`` seconds an episode, one step, a
reward of half the action, so no table ever reaches fitness 1.0 and every run plays its generations.

    PYTHONPATH=benchmarks GAFRAME_PLUGINS=slowsim gaframe run --env slowsim --set sleep=0.005 ...

Its tables have 256 one-bit entries (the perception is the reset seed's low byte), so tables of a
population differ and the game is not deterministic: nothing is cached, every table is played.
"""

import time

import numpy as np

import gaframe
from gaframe import ActionCodecSpec, EnvironmentSpec, FitnessSpec, PerceptionSpec


class SlowSim:
    """One step an episode, ``sleep`` seconds of wall time in it."""

    def __init__(self, sleep: float = 0.005) -> None:
        if isinstance(sleep, bool) or not isinstance(sleep, (int, float)) or sleep < 0:
            raise gaframe.GaframeError(f"slowsim: sleep must be a number of seconds >= 0, got {sleep!r}")
        self.sleep = float(sleep)

    def reset(self, *, seed=None, options=None):
        self.start = int(seed or 0) % 256
        return self.start, {}

    def step(self, action):
        time.sleep(self.sleep)
        return self.start, 0.5 * float(action), True, False, {}


class Seed:
    """The episode's seed, modulo 256 (n = 8 bits)."""

    n = 8

    def __call__(self, observation) -> int:
        return int(observation)


class Bit:
    """0 or 1 (k = 1 bit)."""

    k = 1
    names = ("zero", "one")

    def decode(self, code: int) -> int:
        return int(code)


class Half:
    """The episode's reward: half its action, never 1.0."""

    def __call__(self, episodes) -> np.ndarray:
        return np.asarray(episodes.reward, dtype=np.float64)


@gaframe.hookimpl
def gaframe_environments():
    yield EnvironmentSpec(name="slowsim", factory="slowsim:SlowSim", summary="a simulator that sleeps an episode",
                          perception="seed-byte", codec="bit", fitness="half")


@gaframe.hookimpl
def gaframe_perceptions():
    yield PerceptionSpec(name="seed-byte", factory="slowsim:Seed", summary="the seed's low byte (n=8)",
                         environments=("slowsim",))


@gaframe.hookimpl
def gaframe_action_codecs():
    yield ActionCodecSpec(name="bit", factory="slowsim:Bit", summary="0 or 1 (k=1)", environments=("slowsim",))


@gaframe.hookimpl
def gaframe_fitness_functions():
    yield FitnessSpec(name="half", factory="slowsim:Half", summary="half the action", environments=("slowsim",))
