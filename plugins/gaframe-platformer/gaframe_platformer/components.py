"""The platformer's perception, action codec and fitness functions."""

from __future__ import annotations

import numpy as np

from gaframe import Episodes
from gaframe_platformer.physics import AHEAD_CELLS, ENEMY_NAMES, RUN_NAMES, WALL_NAMES, WALK_NAMES


class GridSensors:
    """12 bits: an enemy-or-hole sensor of 7 cells, then a wall sensor of 5 cells (see docs/platformer.md).

    The game computes the code (it knows the enemies and the tiles); this perception
    passes it on and names it.
    """

    n = 12

    def __call__(self, observation) -> int:
        return int(observation)

    def describe(self, code: int) -> str:
        enemy = [ENEMY_NAMES[i] for i in range(7) if code >> (11 - i) & 1]
        wall = [WALL_NAMES[i] for i in range(5) if code >> (4 - i) & 1]
        bits = format(code, "012b")
        return (f"enemy/hole {bits[:7]} ({', '.join(enemy) or 'none'}), "
                f"wall {bits[7:]} ({', '.join(wall) or 'none'})")


class GridAhead:
    """14 bits: grid12's, then an enemy-or-hole bit two columns right (the cells at the character's
    row and the one below: ``AHEAD_CELLS``), then whether the character stands on the ground
    (so a jump would start): code = grid12 << 2 | ahead << 1 | on_ground. 16,384 entries.

    The game casts the two extra bits when asked (``observation.ahead``), from the state the
    observation was read in.
    """

    n = 14

    def __call__(self, observation) -> int:
        ahead = getattr(observation, "ahead", None)
        if ahead is None:
            raise ValueError(f"grid14 reads the platformer's readings (their look-ahead bits), got {observation!r}")
        return int(observation) << 2 | int(ahead)

    def describe(self, code: int) -> str:
        extra = [f"danger 2 right ({', '.join(f'{r:+d},{c:+d}' for r, c in AHEAD_CELLS)})"] if code & 0b10 else []
        return (f"{GridSensors().describe(code >> 2)}; {', '.join(extra) + '; ' if extra else ''}"
                f"{'on the ground' if code & 1 else 'in the air'}")


class Controls:
    """2-bit actions: 00 move left, 01 move right, 10 jump, 11 right + jump.

    On a game built with ``actions=run``, 3-bit actions: the same four codes, then
    100 run left, 101 run right, 110 run left + jump, 111 run right + jump (the kernel
    hands the factory the built game as ``env``).
    """

    k = 2
    names = WALK_NAMES

    def __init__(self, env=None) -> None:
        if getattr(env, "actions", "walk") == "run":
            self.k, self.names = 3, RUN_NAMES

    def decode(self, code: int) -> int:
        return int(code)


class PaperProgress:
    """The paper's (default): progress toward the flag as a fraction, 1.0 at the flag, epsilon on death."""

    def __init__(self, epsilon: float = 0.001) -> None:
        self.epsilon = float(epsilon)

    def __call__(self, episodes: Episodes) -> np.ndarray:
        info = episodes.info
        progress = np.clip(np.asarray(info["progress"], dtype=np.float64), 0.0, 1.0)
        return np.where(np.asarray(info["dead"], dtype=bool), self.epsilon, progress)


class KeptProgress:
    """Progress toward the flag as a fraction, kept even when the character dies; 1.0 at the flag."""

    def __call__(self, episodes: Episodes) -> np.ndarray:
        return np.clip(np.asarray(episodes.info["progress"], dtype=np.float64), 0.0, 1.0)
