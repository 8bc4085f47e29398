"""The compiled training path: a whole population of vehicles, one numba kernel.

Same world as ``env.py`` with the same arithmetic: headings come from the
same 12-entry direction table, positions advance by ``speed * direction``
exactly as pymunk's kinematic body does, sensors are chipmunk's segment
query and a crash is chipmunk's circle/segment test, written out operation
for operation (so even a ray that ends exactly on a wall agrees), and gates
use ``crosses`` (the function the game itself calls), compiled.
"""

from __future__ import annotations

import numba
import numpy as np


def crosses(px: float, py: float, qx: float, qy: float, ax: float, ay: float, bx: float, by: float) -> bool:
    """Does the move p -> q cross segment a-b (touching counts on the q side only)?

    Plain float arithmetic: the game calls it as Python, the kernel compiles
    this very function. It lives here, beside every other compiled function,
    because numba's cache is keyed by the file: a kernel whose helpers lived
    in another file would not be recompiled when they change.
    """
    rx, ry = qx - px, qy - py
    sx, sy = bx - ax, by - ay
    denom = rx * sy - ry * sx
    if denom == 0.0:
        return False
    t = ((ax - px) * sy - (ay - py) * sx) / denom
    u = ((ax - px) * ry - (ay - py) * rx) / denom
    return 0.0 < t <= 1.0 and 0.0 <= u <= 1.0



_crosses = numba.njit(cache=True)(crosses)


class WallGrid:
    """Walls bucketed on a uniform grid of cells one sensor range wide.

    The list of a cell holds every wall whose bounding box meets the 3 x 3
    block of cells around it: all a ray of length <= ``cell`` (or the
    vehicle's circle) from a point in the cell can touch. Testing that
    superset gives exactly the answers of testing every wall, faster.
    """

    def __init__(self, walls: np.ndarray, cell: float) -> None:
        lo = np.minimum(walls[:, :2], walls[:, 2:]).min(axis=0) - 2 * cell
        hi = np.maximum(walls[:, :2], walls[:, 2:]).max(axis=0) + 2 * cell
        self.x0, self.y0, self.cell = float(lo[0]), float(lo[1]), float(cell)
        self.nx, self.ny = (np.ceil((hi - lo) / cell).astype(int) + 1).tolist()
        wlo = (np.minimum(walls[:, :2], walls[:, 2:]) - lo) / cell
        whi = (np.maximum(walls[:, :2], walls[:, 2:]) - lo) / cell
        lists = []
        for cy in range(self.ny):
            for cx in range(self.nx):
                # the block [cx-1, cx+2) x [cy-1, cy+2) in cell units
                hit = (wlo[:, 0] <= cx + 2) & (whi[:, 0] >= cx - 1) & (wlo[:, 1] <= cy + 2) & (whi[:, 1] >= cy - 1)
                lists.append(np.flatnonzero(hit))
        self.starts = np.zeros(len(lists) + 1, dtype=np.int64)
        self.starts[1:] = np.cumsum([len(x) for x in lists])
        self.items = np.concatenate(lists).astype(np.int64) if lists else np.zeros(0, np.int64)

    def arrays(self):
        return (self.starts, self.items, self.x0, self.y0, self.cell, self.nx, self.ny)


@numba.njit(cache=True)
def _cell_walls(x, y, starts, items, x0, y0, cell, nx, ny):
    cx = min(max(int((x - x0) // cell), 0), nx - 1)
    cy = min(max(int((y - y0) // cell), 0), ny - 1)
    c = cy * nx + cx
    return items[starts[c]:starts[c + 1]]


def wall_normals(walls: np.ndarray) -> np.ndarray:
    """(S, 2) unit normals as chipmunk computes them: rperp(v * (1 / (|v| + DBL_MIN)))."""
    dx, dy = walls[:, 2] - walls[:, 0], walls[:, 3] - walls[:, 1]
    inv = 1.0 / (np.sqrt(dx * dx + dy * dy) + np.finfo(np.float64).tiny)
    return np.stack([dy * inv, -(dx * inv)], axis=1)


@numba.njit(cache=True)
def _ray_hits(ax, ay, bx, by, walls, normals, near):
    """chipmunk's segment query against a zero-radius segment, operation for operation.

    Hit when the ray's line meets the wall (ends included) and a and b lie
    strictly on opposite sides of the wall's line: a ray that ends exactly on
    a wall does not see it, as in pymunk.
    """
    deltax, deltay = bx - ax, by - ay
    for w in near:
        nx, ny = normals[w, 0], normals[w, 1]
        sax, say = walls[w, 0] - ax, walls[w, 1] - ay
        sbx, sby = walls[w, 2] - ax, walls[w, 3] - ay
        d = sax * nx + say * ny
        if (deltax * say - deltay * sax) * (deltax * sby - deltay * sbx) <= 0.0:
            ad = -d
            bd = (deltax * nx + deltay * ny) - d
            if ad * bd < 0.0:
                return True
    return False


@numba.njit(cache=True)
def _touches(x, y, radius, walls, near):
    r2 = radius * radius
    for w in near:
        ax, ay = walls[w, 0], walls[w, 1]
        dx, dy = walls[w, 2] - ax, walls[w, 3] - ay
        t = (dx * (x - ax) + dy * (y - ay)) / (dx * dx + dy * dy)
        t = min(max(t, 0.0), 1.0)
        nx, ny = x - (ax + dx * t), y - (ay + dy * t)
        if nx * nx + ny * ny < r2:
            return True
    return False


@numba.njit(cache=True)
def _sense(x, y, j, dirs, sensor_range, offsets, walls, normals, near):
    code = 0
    for i in range(offsets.shape[0]):
        d = (j + offsets[i]) % 12
        ex, ey = x + sensor_range * dirs[d, 0], y + sensor_range * dirs[d, 1]
        code = code * 2 + (1 if _ray_hits(x, y, ex, ey, walls, normals, near) else 0)
    return code


@numba.njit(cache=True)
def simulate(tables, walls, normals, grid, gates, forward, dirs, x0, y0, speed, radius, sensor_range, offsets,
             turns, required, max_steps, record):
    starts, items, gx0, gy0, cell, gnx, gny = grid
    n, _, m = tables.shape
    g = gates.shape[0]
    steps = np.zeros(n, np.int64)
    progress = np.zeros(n, np.int64)
    crashed = np.zeros(n, np.bool_)
    finished = np.zeros(n, np.bool_)
    xy = np.zeros((n, 2))
    heading = np.zeros(n, np.int64)  # the final heading index j: heading = start + 30 j degrees
    visited = np.zeros((n, tables.shape[1]), np.bool_)
    codes = np.full((n, max(record, 1)), -1, np.int64)
    for i in range(n):
        x, y, j, t, p = x0, y0, 0, 0, 0
        done = False
        while not done:
            near = _cell_walls(x, y, starts, items, gx0, gy0, cell, gnx, gny)
            s = _sense(x, y, j, dirs, sensor_range, offsets, walls, normals, near)
            visited[i, s] = True
            for a in range(m):
                if record > 0:
                    codes[i, t] = s
                j = (j + turns[tables[i, s, a]]) % 12
                nx, ny = x + speed * dirs[j, 0], y + speed * dirs[j, 1]
                k = p % g
                if _crosses(x, y, nx, ny, gates[k, 0], gates[k, 1], gates[k, 2], gates[k, 3]) and \
                        (nx - x) * forward[k, 0] + (ny - y) * forward[k, 1] > 0.0:
                    p += 1
                x, y = nx, ny
                t += 1
                if _touches(x, y, radius, walls, _cell_walls(x, y, starts, items, gx0, gy0, cell, gnx, gny)):
                    crashed[i] = True
                    done = True
                elif p >= required:
                    finished[i] = True
                    done = True
                elif t >= max_steps:
                    done = True
                if done:
                    break
        steps[i], progress[i] = t, p
        xy[i, 0], xy[i, 1] = x, y
        heading[i] = j
    return steps, progress, crashed, finished, xy, heading, visited, codes
