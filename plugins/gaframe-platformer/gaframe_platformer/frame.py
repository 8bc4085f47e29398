"""The platformer's visible screen as an RGB frame, drawn with numpy alone (no figure per frame).

``PlatformerEnv.render()`` calls :func:`render`: one screen (``physics.VIEW``, 16 tiles)
of the level around the character, as the game scrolls it: sky, blocks, the holes' tiles
(what the enemy sensor reports as holes), the flag pole, the enemies that are alive and
the character, at ``SCALE`` pixels per unit. The whole level's background is drawn once
per env; each frame copies its window and draws the moving boxes.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from gaframe_platformer import physics as P

SCALE = 2
SKY = (170, 210, 250)
BLOCK = (140, 90, 50)
HOLE = (25, 25, 25)
POLE = (30, 160, 60)
ENEMY = (210, 40, 40)
CHARACTER = (40, 70, 200)
DEAD = (120, 0, 120)


def _background(env: Any) -> np.ndarray:
    lv = env.level
    rows, cols = lv.shape
    tiles = np.full((rows, cols, 3), SKY, np.uint8)
    tiles[lv.solid] = BLOCK
    tiles[env.holes] = HOLE
    image = np.repeat(np.repeat(tiles, P.TILE, axis=0), P.TILE, axis=1)
    pole = lv.flag * P.TILE
    image[:, pole:pole + 3] = POLE
    return image


def _box(image: np.ndarray, x: int, y: int, w: int, h: int, colour: tuple[int, int, int]) -> None:
    height, width = image.shape[:2]
    x0, x1, y0, y1 = max(x, 0), min(x + w, width), max(y, 0), min(y + h, height)
    if x0 < x1 and y0 < y1:
        image[y0:y1, x0:x1] = colour


def render(env: Any) -> np.ndarray:
    """(rows x 16 x SCALE, 16 x 16 x SCALE, 3) uint8: the screen the character is on, as it is now."""
    background = getattr(env, "_background", None)
    if background is None:
        background = env._background = _background(env)
    total = background.shape[1]
    left = int(min(max(env.x + P.CW // 2 - P.VIEW // 2, 0), max(total - P.VIEW, 0)))
    image = background[:, left:left + P.VIEW].copy()
    ex, ey, alive = env._enemies()
    for e in np.flatnonzero(alive):
        _box(image, int(ex[e]) - left, int(ey[e]), P.EW, P.EH, ENEMY)
    _box(image, int(env.x) - left, int(env.y), P.CW, P.CH, DEAD if env.died else CHARACTER)
    return np.repeat(np.repeat(image, SCALE, axis=0), SCALE, axis=1)
