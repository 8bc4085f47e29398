"""The maze's current state as an RGB frame, drawn with numpy alone (no figure per frame).

``MazeEnv.render()`` calls :func:`render`: the map (road light, walls dark), the items
still to come as small dots, the current item as an orange square and the character as a
blue disk. The map is drawn once per env and copied for each frame.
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


def _circle(size: int, radius: float) -> np.ndarray:
    yy, xx = np.mgrid[0:size, 0:size] + 0.5 - size / 2
    return xx ** 2 + yy ** 2 <= radius ** 2


def render(env: Any) -> np.ndarray:
    """(rows x 24, cols x 24, 3) uint8: the map, the items, the character as they are now."""
    background = getattr(env, "_background", None)
    if background is None:
        tiles = np.where(env.map.road[:, :, None], np.array(ROAD, np.uint8), np.array(WALL, np.uint8))
        background = env._background = np.repeat(np.repeat(tiles, CELL, axis=0), CELL, axis=1).astype(np.uint8)
    image = background.copy()

    def cell(r: int, c: int) -> np.ndarray:
        return image[r * CELL:(r + 1) * CELL, c * CELL:(c + 1) * CELL]

    for r, c in env.map.items[env.k + 1:]:
        cell(r, c)[_circle(CELL, CELL * 0.18)] = LATER
    if env.k < len(env.map.items):
        r, c = env.map.items[env.k]
        cell(r, c)[4:-4, 4:-4] = ITEM
    cell(env.r, env.c)[_circle(CELL, CELL * 0.36)] = CHARACTER
    return image
