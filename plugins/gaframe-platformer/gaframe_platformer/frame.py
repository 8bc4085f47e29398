"""The platformer's visible screen as an RGB frame, drawn with numpy alone (no figure per frame).

``PlatformerEnv.render()`` calls :func:`render`: one screen (``physics.VIEW``, 16 tiles)
of the level around the character, as the game scrolls it: sky, blocks, the holes' tiles
(what the enemy sensor reports as holes), the flag pole, the enemies that are alive and
the character, at ``SCALE`` pixels per unit, with a dotted trail of its last ``TRAIL``
ticks (so a move back shows on a still frame, whose screen scrolls with the character).
The whole level's background is drawn once per env; each frame copies its window and
draws the moving boxes. The trail is remembered on the env between calls
(``env._trail``): rendered after every step, as ``gaframe replay`` does, it holds every
tick; a state rendered alone shows none.
:func:`moments` picks the frames of ``gaframe replay --filmstrip``.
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
TRAIL_DOT = (90, 120, 230)
TRAIL = 24  # ticks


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
    trail = getattr(env, "_trail", None)
    if trail is None or env.t == 0 or env.t <= trail[-1][0] - 1 or env.t > trail[-1][0] + 1:
        trail = env._trail = [(env.t, env.x, env.y)]  # a new episode, or a state rendered out of turn
    elif env.t == trail[-1][0] + 1:
        trail.append((env.t, env.x, env.y))
        del trail[:-TRAIL - 1]
    for _, x, y in trail[:-1]:
        _box(image, int(x) + P.CW // 2 - 1 - left, int(y) + P.CH // 2 - 1, 2, 2, TRAIL_DOT)
    ex, ey, alive = env._enemies()
    for e in np.flatnonzero(alive):
        _box(image, int(ex[e]) - left, int(ey[e]), P.EW, P.EH, ENEMY)
    _box(image, int(env.x) - left, int(env.y), P.CW, P.CH, DEAD if env.died else CHARACTER)
    return np.repeat(np.repeat(image, SCALE, axis=0), SCALE, axis=1)


def moments(env: Any, episode: Any, before: int = 12) -> list[tuple[int, str]]:
    """The frames of ``gaframe replay --filmstrip``: around a move back and the jump after it (the paper's Figure 9).

    A move back is a step whose x is less than the step's before (an entry that plays
    ``left``, walking or running). The one chosen is, of those followed by a jump within
    60 ticks (else of all), the one that starts with an enemy nearest the character; the panels: ``before`` ticks earlier, where it starts, where
    it turns forward again, the take-off, the top of the jump and the landing (the
    enemies as they are at each). An episode without a move back gets six evenly spaced
    moments, the first one saying so.
    """
    trace = episode.trace
    xs = np.array([t["x"] for t in trace])
    ys = np.array([t["y"] for t in trace])
    last = len(trace) - 1
    back = np.flatnonzero(np.diff(xs) < 0) + 1  # frame i moved back from frame i - 1
    if not back.size:
        picks = sorted(set(np.linspace(0, last, min(6, last + 1)).round().astype(int).tolist()))
        return [(i, "no move back in this episode" if i == 0 else "") for i in picks]
    starts = back[np.r_[True, np.diff(back) > 1]]

    def jump_after(i: int) -> int | None:
        rising = np.flatnonzero(np.diff(ys[i:min(i + 60, last) + 1]) < 0)
        return int(i + rising[0] + 1) if rising.size else None

    jumping = [int(s) for s in starts if jump_after(int(s)) is not None] or [int(s) for s in starts]
    start = min(jumping, key=lambda i: (_nearest_enemy(env, xs, ys, i - 1), i))
    turn = start
    while turn + 1 <= last and xs[turn + 1] < xs[turn]:
        turn += 1
    out = [(max(start - 1 - before, 0), f"{before} ticks before"), (start - 1, "decides to move back"),
           (turn, "turns forward")]
    take_off = jump_after(start)
    if take_off is not None:
        out.append((take_off, "jumps"))
        top = take_off
        while top + 1 <= last and ys[top + 1] < ys[top]:
            top += 1
        out.append((top, "top of the jump"))
        land = top + 1  # the end of the fall: the first tick whose next does not go lower
        while land + 1 <= last and not (ys[land] > ys[land - 1] and ys[land + 1] <= ys[land]):
            land += 1
        land = min(land, last)
        out.append((land, "lands"))
    seen: dict[int, str] = {}
    for i, text in out:
        seen[i] = f"{seen[i]}, {text}" if i in seen else text
    return sorted(seen.items())


def _nearest_enemy(env: Any, xs: np.ndarray, ys: np.ndarray, t: int) -> float:
    """How far (in units, centre to centre) the nearest live enemy is from the character at tick t of a trace."""
    best = np.inf
    for e in range(len(env.enemy_x0)):
        woke = np.flatnonzero(xs[:t + 1] + P.VIEW >= env.enemy_x0[e])  # as PlatformerEnv._activate
        if not woke.size:
            continue
        age = t - woke[0]
        if env.ealive[age, e]:
            best = min(best, float(np.hypot(env.ex[age, e] + P.EW / 2 - xs[t] - P.CW / 2,
                                            env.ey[age, e] + P.EH / 2 - ys[t] - P.CH / 2)))
    return best
