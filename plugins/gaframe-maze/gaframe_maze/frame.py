"""The maze's current state as an RGB frame, drawn with numpy alone (no figure per frame).

``MazeEnv.render()`` calls :func:`render`: the map (road light, walls dark), the items
still to come as small dots, the current item as an orange square, the character as a
blue disk, and each item's episode as a trail in that item's colour (``TRAILS``): the
cells walked since the current item became the target, and the whole walk to the item
before it (the paper's Figure 12 shows one such walk per item). Items already reached
are small squares of their colour, a missed one with a dark centre. The map is drawn
once per env and copied for each frame.

The trails are remembered on the env between calls (``env._trails``): rendered after
every step, as ``gaframe replay`` does, they hold every cell walked; a state rendered
without the steps before it shows the trail from the cell it was first seen in.
:func:`moments` picks the frames of ``gaframe replay --filmstrip``: the step that ends
each item's episode.
"""

from __future__ import annotations

from typing import Any

import numpy as np

CELL = 24           # pixels per cell
ROAD = (235, 235, 228)
WALL = (60, 62, 72)
LATER = (250, 200, 120)
ITEM = (245, 130, 20)
CHARACTER = (40, 90, 200)
TRAILS = ((0, 150, 136), (156, 39, 176), (76, 140, 60), (214, 40, 110), (121, 85, 72), (0, 160, 200))
MISSED = (20, 20, 20)


def _circle(size: int, radius: float) -> np.ndarray:
    yy, xx = np.mgrid[0:size, 0:size] + 0.5 - size / 2
    return xx ** 2 + yy ** 2 <= radius ** 2


def trail_colour(item: int) -> tuple[int, int, int]:
    return TRAILS[item % len(TRAILS)]


class Trails:
    """The cells of each item's episode so far, followed from one rendered state to the next."""

    def __init__(self, env: Any) -> None:
        self.t, self.k, self.collected = env.t, env.k, env.collected
        self.paths: dict[int, list[tuple[int, int]]] = {env.k: [(env.r, env.c)]}
        self.missed: set[int] = set()

    def follow(self, env: Any) -> None:
        if env.t == self.t:
            return
        here = (env.r, env.c)
        self.paths.setdefault(self.k, []).append(here)
        if env.k != self.k:  # the last step ended item self.k (and any the character then stood on)
            if env.collected - self.collected < env.k - self.k:
                self.missed.add(self.k)
            for item in range(self.k + 1, env.k + 1):
                self.paths[item] = [here]
        self.t, self.k, self.collected = env.t, env.k, env.collected


def _trails(env: Any) -> Trails:
    trails = getattr(env, "_trails", None)
    if trails is None or env.t == 0 or env.t < trails.t or env.k < trails.k:
        trails = env._trails = Trails(env)  # a new episode
    else:
        trails.follow(env)
    return trails


def _line(image: np.ndarray, a: tuple[int, int], b: tuple[int, int], colour: tuple[int, int, int]) -> None:
    """A 4-pixel band from the centre of cell a to the centre of cell b (neighbours, or the same cell)."""
    (r0, c0), (r1, c1) = sorted([a, b])
    half, mid = 2, CELL // 2
    y0, y1 = r0 * CELL + mid - half, r1 * CELL + mid + half
    x0, x1 = c0 * CELL + mid - half, c1 * CELL + mid + half
    image[y0:y1, x0:x1] = colour


def render(env: Any) -> np.ndarray:
    """(rows x 24, cols x 24, 3) uint8: the map, the items, the trails, the character as they are now."""
    background = getattr(env, "_background", None)
    if background is None:
        tiles = np.where(env.map.road[:, :, None], np.array(ROAD, np.uint8), np.array(WALL, np.uint8))
        background = env._background = np.repeat(np.repeat(tiles, CELL, axis=0), CELL, axis=1).astype(np.uint8)
    image = background.copy()
    trails = _trails(env)

    def cell(r: int, c: int) -> np.ndarray:
        return image[r * CELL:(r + 1) * CELL, c * CELL:(c + 1) * CELL]

    for item in (env.k - 1, env.k):  # the walk to the item before, and the current one's
        path = trails.paths.get(item, [])
        for a, b in zip(path, path[1:]):
            if abs(a[0] - b[0]) + abs(a[1] - b[1]) <= 1:  # skipped states draw no line through walls
                _line(image, a, b, trail_colour(item))
    for item, (r, c) in enumerate(env.map.items[:env.k]):
        cell(r, c)[7:-7, 7:-7] = trail_colour(item)
        if item in trails.missed:
            cell(r, c)[10:-10, 10:-10] = MISSED
    for r, c in env.map.items[env.k + 1:]:
        cell(r, c)[_circle(CELL, CELL * 0.18)] = LATER
    if env.k < len(env.map.items):
        r, c = env.map.items[env.k]
        cell(r, c)[4:-4, 4:-4] = ITEM
    cell(env.r, env.c)[_circle(CELL, CELL * 0.36)] = CHARACTER
    return image


def moments(episode: Any) -> list[tuple[int, str]]:
    """The frame that ends each item's episode, like the paper's Figure 12 (one panel per item)."""
    trace = episode.trace
    out: list[tuple[int, str]] = []
    start = 0
    for i in range(1, len(trace)):
        before, after = trace[i - 1], trace[i]
        if after["item"] == before["item"]:
            continue
        item = before["item"]
        got = after["collected"] > before["collected"]
        out.append((i, f"item {item + 1} {'collected' if got else 'missed'} in {i - start} moves"))
        start = i
    return out or [(len(trace) - 1, "no item reached")]
