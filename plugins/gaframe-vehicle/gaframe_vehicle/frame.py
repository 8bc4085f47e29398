"""The vehicle's current state as an RGB frame, drawn with numpy alone (no figure per frame).

``VehicleEnv.render()`` calls :func:`render`: the course's walls (black) and gates
(pale green), the five sensor rays (lit orange up to the wall they meet, grey where they
see nothing), the path driven since the reset (pale blue) and the vehicle (blue, red once
it has crashed) with a tick for its heading. The course's background is drawn once per
env; the path is drawn onto a copy of it one step at a time (``env._trail``), so a
vehicle rendered after every step, as ``gaframe replay`` does, shows its whole path; a
state rendered alone shows none.
"""

from __future__ import annotations

from typing import Any

import numpy as np

SCALE = 16          # pixels per unit of the course
WALL = (20, 20, 20)
GATE = (200, 230, 200)
RAY_LIT = (255, 140, 0)
RAY_CLEAR = (190, 190, 190)
BODY = (40, 90, 200)
CRASHED = (220, 30, 30)
PATH = (160, 190, 240)


def line(image: np.ndarray, x0: float, y0: float, x1: float, y1: float, colour: tuple[int, int, int],
         width: int = 1) -> None:
    """A straight line in pixel coordinates, ``width`` pixels thick, clipped to the image."""
    n = int(max(abs(x1 - x0), abs(y1 - y0))) + 2
    xs = np.rint(np.linspace(x0, x1, n)).astype(np.int64)
    ys = np.rint(np.linspace(y0, y1, n)).astype(np.int64)
    h, w = image.shape[:2]
    for dx in range(width):
        for dy in range(width):
            px, py = xs + dx - width // 2, ys + dy - width // 2
            ok = (px >= 0) & (px < w) & (py >= 0) & (py < h)
            image[py[ok], px[ok]] = colour


def disk(image: np.ndarray, cx: float, cy: float, r: float, colour: tuple[int, int, int]) -> None:
    """A filled disk in pixel coordinates, clipped to the image."""
    h, w = image.shape[:2]
    x0, x1 = max(int(cx - r) - 1, 0), min(int(cx + r) + 2, w)
    y0, y1 = max(int(cy - r) - 1, 0), min(int(cy + r) + 2, h)
    if x0 >= x1 or y0 >= y1:
        return
    yy, xx = np.mgrid[y0:y1, x0:x1]
    inside = (xx - cx) ** 2 + (yy - cy) ** 2 <= r * r
    image[y0:y1, x0:x1][inside] = colour


class Canvas:
    """The course drawn once: its walls and gates, and the world -> pixel transform."""

    def __init__(self, env: Any) -> None:
        walls = env.course.walls
        margin = env.radius + 0.5
        self.x0 = float(min(walls[:, 0].min(), walls[:, 2].min())) - margin
        self.y1 = float(max(walls[:, 1].max(), walls[:, 3].max())) + margin
        width = float(max(walls[:, 0].max(), walls[:, 2].max())) + margin - self.x0
        height = self.y1 - float(min(walls[:, 1].min(), walls[:, 3].min())) + margin
        self.background = np.full((int(np.ceil(height * SCALE)), int(np.ceil(width * SCALE)), 3), 255, np.uint8)
        for g in env.course.gates:
            line(self.background, *self.px(g[0], g[1]), *self.px(g[2], g[3]), GATE)
        for w in walls:
            line(self.background, *self.px(w[0], w[1]), *self.px(w[2], w[3]), WALL, width=2)

    def px(self, x: float, y: float) -> tuple[float, float]:
        """World (x, y), y up -> pixel (column, row), rows down."""
        return (x - self.x0) * SCALE, (self.y1 - y) * SCALE


def render(env: Any) -> np.ndarray:
    """(H, W, 3) uint8: the course, the sensor rays and the vehicle as they are now."""
    from gaframe_vehicle.env import SENSOR_OFFSETS

    canvas = getattr(env, "_canvas", None)
    if canvas is None:
        canvas = env._canvas = Canvas(env)
    x, y = env.body.position
    cx, cy = canvas.px(x, y)
    trail = getattr(env, "_trail", None)
    if trail is None or env.t == 0 or env.t not in (trail[0], trail[0] + 1):  # a new episode, or out of turn
        trail = env._trail = [env.t, (cx, cy), canvas.background.copy()]
    elif env.t == trail[0] + 1:
        line(trail[2], *trail[1], cx, cy, PATH, width=2)
        trail[0], trail[1] = env.t, (cx, cy)
    image = trail[2].copy()
    for off in SENSOR_OFFSETS:
        d = env.dirs[(env.j + off) % 12]
        end = (x + env.sensor_range * d[0], y + env.sensor_range * d[1])
        hit = env.space.segment_query_first((x, y), end, 0.0, env._ray_filter)
        if hit is None:
            line(image, cx, cy, *canvas.px(*end), RAY_CLEAR)
        else:
            hx, hy = canvas.px(hit.point.x, hit.point.y)
            line(image, cx, cy, hx, hy, RAY_LIT, width=2)
            disk(image, hx, hy, 2.5, RAY_LIT)
    disk(image, cx, cy, env.radius * SCALE, CRASHED if env.crashed else BODY)
    d = env.dirs[env.j]
    line(image, cx, cy, *canvas.px(x + env.radius * d[0], y + env.radius * d[1]), (255, 255, 255), width=2)
    return image
