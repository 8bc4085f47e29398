"""The vehicle's perception, action codec and the two fitness functions."""

from __future__ import annotations

import numpy as np

from gaframe import Episodes

SENSOR_NAMES = ("left 60", "left 30", "ahead", "right 30", "right 60")


class RangeSensors:
    """Five range-sensor bits -> a 5-bit code; the leftmost sensor is the most significant bit.

    So code 0b10100 ("sensors 10100") means: walls seen at 60 degrees left and ahead.
    """

    n = 5

    def __call__(self, observation) -> int:
        code = 0
        for bit in observation:
            code = code * 2 + int(bit)
        return code

    def describe(self, code: int) -> str:
        bits = format(code, "05b")
        seen = [name for name, b in zip(SENSOR_NAMES, bits) if b == "1"]
        return f"sensors {bits} ({', '.join(seen) if seen else 'clear'})"


class TwoRangeSensors:
    """The five sensors, each at two ranges: a wall within half the sensor range (1.0 m), and within
    the whole (2.0 m): 10 bits, 1024 entries, of which 3^5 = 243 can occur (near implies far).

    Per sensor, left to right, two bits, far then near: code = sum over sensors of
    (far << 1 | near) << 2 * (4 - i). The far bits are ``range5``'s (the observation); the
    near ones the game casts when asked (``observation.near``, rays of half the length from
    the same pose, on the scenario the observation came from).
    """

    n = 10

    def __call__(self, observation) -> int:
        near = getattr(observation, "near", None)
        if near is None:
            raise ValueError(f"range5x2 reads the vehicle's readings (their near bits), got {observation!r}")
        code = 0
        for far_bit, near_bit in zip(observation, near):
            code = code * 4 + int(far_bit) * 2 + int(near_bit)
        return code

    def describe(self, code: int) -> str:
        pairs = [(code >> 2 * (4 - i)) & 0b11 for i in range(5)]
        if any(p == 0b01 for p in pairs):
            return f"sensors {format(code, '010b')} (never perceived: near without far)"
        seen = [f"{name} {'near' if p == 0b11 else 'far'}" for name, p in zip(SENSOR_NAMES, pairs) if p]
        return f"sensors {' '.join(format(p, '02b') for p in pairs)} ({', '.join(seen) if seen else 'clear'})"


class Steering:
    """2-bit codes: 00 straight, 01 turn left 30 degrees, 10 turn right 30 degrees, 11 straight.

    ``decode`` gives the heading change in 30-degree steps (counter-clockwise positive).
    """

    k = 2
    names = ("straight", "turn left", "turn right", "straight (code 3)")
    _turns = (0, 1, -1, 0)

    def decode(self, code: int) -> int:
        return self._turns[code]


class ShapedProgress:
    """The default: the fraction of the required gates passed before the episode ended; 1.0 for the laps."""

    def __call__(self, episodes: Episodes) -> np.ndarray:
        info = episodes.info
        progress = np.asarray(info["progress"], dtype=np.float64) / np.asarray(info["required"], dtype=np.float64)
        return np.where(np.asarray(info["finished"], dtype=bool), 1.0, np.clip(progress, 0.0, 1.0))


class PaperFitness:
    """The paper's: 1.0 after the laps, epsilon otherwise (a crash, or the step cap)."""

    def __init__(self, epsilon: float = 0.001) -> None:
        self.epsilon = float(epsilon)

    def __call__(self, episodes: Episodes) -> np.ndarray:
        return np.where(np.asarray(episodes.info["finished"], dtype=bool), 1.0, self.epsilon)
