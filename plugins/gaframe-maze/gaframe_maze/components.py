"""The navigator's perception, move codec and fitness functions."""

from __future__ import annotations

import numpy as np

from gaframe import Episodes

SIGN_BITS = {0: 0b00, 1: 0b01, -1: 0b10}  # 0b11 is never produced
BITS_SIGN = {0b00: 0, 0b01: 1, 0b10: -1}


class ItemDirection:
    """(dx, dy) of the current item, each -1, 0 or +1, as 2 bits each: code = dx_bits << 2 | dy_bits.

    Bits per value: 0 -> 00, +1 -> 01, -1 -> 10. ``dx`` is +1 when the item is to the right
    (a larger column), ``dy`` is +1 when it is below (a larger row). The 7 codes with a
    ``11`` half never occur: their table entries are never used.
    """

    n = 4

    def __call__(self, observation) -> int:
        r, c, tr, tc = observation
        return SIGN_BITS[int(np.sign(tc - c))] << 2 | SIGN_BITS[int(np.sign(tr - r))]

    def describe(self, code: int) -> str:
        dx, dy = BITS_SIGN.get(code >> 2), BITS_SIGN.get(code & 0b11)
        if dx is None or dy is None:
            return f"code {code:04b} (never perceived)"
        where = {(0, 0): "here", (0, -1): "up", (0, 1): "down", (1, 0): "right", (-1, 0): "left",
                 (1, -1): "up-right", (-1, -1): "up-left", (1, 1): "down-right", (-1, 1): "down-left"}
        return f"item {where[(dx, dy)]} (dx={dx:+d}, dy={dy:+d})"


WALL_NAMES = ("up", "right", "down", "left")


class ItemDirectionWalls:
    """The item's direction (4 bits, as ``ItemDirection``) and the four walls around the character
    (1 bit each: up, right, down, left; 1 = that move is blocked, off the map too): n = 8.

    code = direction_code << 4 | up << 3 | right << 2 | down << 1 | left. A richer perception
    than the paper's: 256 entries instead of 16, of which 9 x 15 can occur (a cell of the road
    has at most three walls around it).
    """

    n = 8

    def __init__(self, env) -> None:
        self.road = np.pad(np.asarray(env.map.road, dtype=bool), 1)  # a wall border

    def __call__(self, observation) -> int:
        r, c, tr, tc = observation
        direction = SIGN_BITS[int(np.sign(tc - c))] << 2 | SIGN_BITS[int(np.sign(tr - r))]
        # the walls of the map the observation was made on (``env.Position.road``): with several maps
        # the kernel builds this perception with the first map's game, and the reference path plays
        # the others through it too. A plain tuple reads the walls of the map it was built with.
        road = getattr(observation, "road", None)
        if road is None:
            road = self.road
        walls = ((not road[r, c + 1]) << 3 | (not road[r + 1, c + 2]) << 2 | (not road[r + 2, c + 1]) << 1
                 | (not road[r + 1, c]))
        return direction << 4 | int(walls)

    def describe(self, code: int) -> str:
        item = ItemDirection().describe(code >> 4)
        walls = [name for bit, name in zip((8, 4, 2, 1), WALL_NAMES) if code & bit]
        return f"{item}; walls {', '.join(walls) if walls else 'none'}"


class Moves:
    """2-bit moves: 00 up, 01 right, 10 down, 11 left."""

    k = 2
    names = ("up", "right", "down", "left")
    arrows = "↑→↓←"

    def decode(self, code: int) -> int:
        return int(code)

    def describe_series(self, codes) -> str:
        return "".join(self.arrows[int(c)] for c in codes)


class ItemsWithCloseness:
    """The default: per item, 1.0 if collected, else half the share of the road distance closed.

    For an item missed, closeness = (d0 - d_min) / d0, with d0 the road distance to the item
    when its episode began and d_min the smallest reached; it earns 0.5 x closeness, so
    collecting always beats coming close. The fitness is the mean over the items.
    """

    def __call__(self, episodes: Episodes) -> np.ndarray:
        info = episodes.info
        items = np.asarray(info["items"], dtype=np.float64)
        return (np.asarray(info["collected"]) + 0.5 * np.asarray(info["closeness"])) / items


class ItemsCollected:
    """The paper's: 1.0 per item collected, averaged over the items."""

    def __call__(self, episodes: Episodes) -> np.ndarray:
        return np.asarray(episodes.info["collected"], dtype=np.float64) / np.asarray(episodes.info["items"])
