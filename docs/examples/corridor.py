"""A plugin module without a distribution: a corridor to walk to its end.

Register it by name, with no packaging: ``gaframe.use_plugin("corridor")`` from Python, or
``PYTHONPATH=docs/examples GAFRAME_PLUGINS=corridor gaframe run --env corridor`` from a shell.
The factories name this module's classes (``"corridor:Corridor"``), so it must be importable by
that name, here and in worker processes.
"""

import numpy as np

import gaframe
from gaframe import ActionCodecSpec, EnvironmentSpec, FitnessSpec, PerceptionSpec


class Corridor:
    """Step forward or back along a corridor of ``length`` cells; the episode ends at its end, or
    after twice as many steps."""

    def __init__(self, length: int = 40) -> None:
        if isinstance(length, bool) or not isinstance(length, int) or length < 1:
            raise gaframe.GaframeError(f"corridor: length must be an integer >= 1, got {length!r}")
        self.length = length

    def reset(self, *, seed=None, options=None):
        self.x = self.t = 0
        return (self.x, self.t), {"x": 0, "length": self.length}

    def step(self, action):
        self.x = max(0, self.x + (1 if action == 1 else -1))
        self.t += 1
        done = self.x >= self.length
        info = {"x": self.x, "length": self.length}
        return (self.x, self.t), float(done), done, self.t >= 2 * self.length, info


class Clock:
    """The step count, modulo 64: every step is a decision of its own (n = 6 bits)."""

    n = 6

    def __call__(self, observation) -> int:
        return observation[1] % 64


class Steps:
    """0 back, 1 forward (k = 1 bit)."""

    k = 1
    names = ("back", "forward")

    def decode(self, code: int) -> int:
        return int(code)


class Walked:
    """The share of the corridor walked: 1.0 at its end."""

    def __call__(self, episodes) -> np.ndarray:
        info = episodes.info
        return np.minimum(np.asarray(info["x"], float) / np.asarray(info["length"], float), 1.0)


@gaframe.hookimpl
def gaframe_environments():
    yield EnvironmentSpec(name="corridor", factory="corridor:Corridor", summary="walk a corridor to its end",
                          perception="clock", codec="steps", fitness="walked")


@gaframe.hookimpl
def gaframe_perceptions():
    yield PerceptionSpec(name="clock", factory="corridor:Clock", summary="the step count (n=6)",
                         environments=("corridor",))


@gaframe.hookimpl
def gaframe_action_codecs():
    yield ActionCodecSpec(name="steps", factory="corridor:Steps", summary="back or forward (k=1)",
                          environments=("corridor",))


@gaframe.hookimpl
def gaframe_fitness_functions():
    yield FitnessSpec(name="walked", factory="corridor:Walked", summary="share of the corridor walked",
                      environments=("corridor",))
