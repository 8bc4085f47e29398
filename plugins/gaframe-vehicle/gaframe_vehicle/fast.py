"""The compiled training path: a whole population of vehicles, one numba kernel.

Same world as ``env.py`` with the same arithmetic: headings come from the
same 12-entry direction table, positions advance by ``speed * direction``
exactly as pymunk's kinematic body does, sensors are chipmunk's segment
query and a crash is chipmunk's circle/segment test, written out operation
for operation (so even a ray that ends exactly on a wall agrees), and gates
use ``crosses`` (the function the game itself calls), compiled.
"""

from __future__ import annotations

import math
import sys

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
    """Walls bucketed on a uniform grid, a list per cell for each of the 12 headings.

    A ray of length ``reach`` in direction ``d`` from any point of a cell stays
    inside the box spanned by the cell and the cell moved by ``reach * d``; the
    cell's list for ``d`` holds every wall whose bounding box meets that box
    (grown by a small margin). The vehicle's circle of radius ``radius`` stays in
    the cell's box grown by the radius: its own list. Testing such a superset gives
    exactly the answers of testing every wall; a point outside the grid tests them
    all. Cells a quarter of the sensor range wide keep the lists short on courses of
    many small obstacles (pillars), where one list for a 3 x 3 block of cells one
    range wide held most of the course.
    """

    def __init__(self, walls: np.ndarray, reach: float, radius: float, dirs: np.ndarray,
                 cells_per_reach: int = 4, spread: float = 0.0) -> None:
        walls = np.asarray(walls, dtype=np.float64)
        cell = reach / cells_per_reach
        wlo, whi = np.minimum(walls[:, :2], walls[:, 2:]), np.maximum(walls[:, :2], walls[:, 2:])
        lo, hi = wlo.min(axis=0) - reach, whi.max(axis=0) + reach
        self.x0, self.y0, self.cell = float(lo[0]), float(lo[1]), float(cell)
        self.nx, self.ny = (np.ceil((hi - lo) / cell).astype(int) + 1).tolist()
        eps = 1e-6 * max(1.0, float(np.abs(np.concatenate([lo, hi])).max()))
        everything = np.arange(len(walls), dtype=np.int64)

        def lists(grow_lo, grow_hi):
            """The cells whose box, grown by ``grow_lo`` below and ``grow_hi`` above (x, y), meets a
            wall's bounding box, the margin ``eps`` wider: per wall a rectangle of cells. One more list at
            the end: every wall."""
            first = np.ceil((wlo - grow_hi - eps - lo) / cell - 1).astype(np.int64)
            last = np.floor((whi + grow_lo + eps - lo) / cell).astype(np.int64)
            first = np.maximum(first, 0)
            last = np.minimum(last, np.array([self.nx - 1, self.ny - 1]))
            spans = np.maximum(last - first + 1, 0)
            counts = spans[:, 0] * spans[:, 1]
            wall = np.repeat(np.arange(len(walls)), counts)
            k = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
            width = np.repeat(np.maximum(spans[:, 0], 1), counts)
            cx, cy = first[wall, 0] + k % width, first[wall, 1] + k // width
            cells = cy * self.nx + cx
            order = np.argsort(cells, kind="stable")
            starts = np.zeros(self.nx * self.ny + 2, dtype=np.int64)
            starts[1:-1] = np.cumsum(np.bincount(cells, minlength=self.nx * self.ny))
            starts[-1] = starts[-2] + len(walls)
            return starts, np.concatenate([wall[order].astype(np.int64), everything])

        self.touch = lists(np.array([radius, radius]), np.array([radius, radius]))
        ray_starts, ray_items = [], []
        for d in range(len(dirs)):
            ray = reach * np.asarray(dirs[d], dtype=np.float64)
            if spread > 0.0:  # any heading within ``spread`` radians of dirs[d]: the arc's bounding box
                lo_reach, hi_reach = arc_reach(math.atan2(ray[1], ray[0]), spread, reach)
                starts, items = lists(lo_reach, hi_reach)
            else:
                starts, items = lists(np.maximum(-ray, 0.0), np.maximum(ray, 0.0))
            ray_starts.append(starts)
            ray_items.append(items)
        offsets = np.cumsum([0] + [len(items) for items in ray_items[:-1]])
        self.rays = (np.stack([starts + off for starts, off in zip(ray_starts, offsets)]),
                     np.concatenate(ray_items))

    def arrays(self):
        return (self.rays[0], self.rays[1], self.touch[0], self.touch[1], self.x0, self.y0, self.cell,
                self.nx, self.ny)


def arc_reach(angle: float, spread: float, reach: float) -> tuple[np.ndarray, np.ndarray]:
    """How far (x, y) below and above its start a ray of length ``reach`` can end when its
    direction is within ``spread`` radians of ``angle``: the largest of -reach * d and of
    reach * d over the arc (its ends and the axis directions inside it), a hair wider."""
    spread = min(spread, math.pi) + 1e-9
    angles = [angle - spread, angle + spread]
    k = math.ceil((angle - spread) / (math.pi / 2))
    while k * math.pi / 2 <= angle + spread:
        angles.append(k * math.pi / 2)
        k += 1
    ends = reach * np.array([[math.cos(a), math.sin(a)] for a in angles])
    return np.maximum(-ends.min(axis=0), 0.0), np.maximum(ends.max(axis=0), 0.0)


_GRIDS: dict[bytes, tuple] = {}


def wall_grid(walls: np.ndarray, reach: float, radius: float, dirs: np.ndarray, spread: float = 0.0) -> tuple:
    """``WallGrid(...).arrays()``, built once per course and sizes in a process (envs of one course share it).

    ``spread`` (radians): the grid serves every heading within it of ``dirs`` (the jittered starts)."""
    walls, dirs = np.ascontiguousarray(walls, dtype=np.float64), np.ascontiguousarray(dirs, dtype=np.float64)
    key = walls.tobytes() + dirs.tobytes() + np.array([reach, radius, spread], dtype=np.float64).tobytes()
    if key not in _GRIDS:
        if len(_GRIDS) >= 32:
            _GRIDS.clear()
        _GRIDS[key] = WallGrid(walls, reach, radius, dirs, spread=spread).arrays()
    return _GRIDS[key]


@numba.njit(cache=True)
def _cell(x, y, x0, y0, cell, nx, ny):
    """The cell of a point; nx * ny (the list of every wall) outside the grid."""
    fx, fy = (x - x0) // cell, (y - y0) // cell
    if not (0.0 <= fx < nx and 0.0 <= fy < ny):
        return nx * ny
    return int(fy) * nx + int(fx)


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
def _sense(x, y, j, dirs, ranges, offsets, walls, normals, ray_starts, ray_items, c):
    """Per sensor (left to right) one bit per range (in ``ranges``' order), most significant first."""
    code = 0
    for i in range(offsets.shape[0]):
        d = (j + offsets[i]) % 12
        near = ray_items[ray_starts[d, c]:ray_starts[d, c + 1]]
        for r in range(ranges.shape[0]):
            ex, ey = x + ranges[r] * dirs[d, 0], y + ranges[r] * dirs[d, 1]
            code = code * 2 + (1 if _ray_hits(x, y, ex, ey, walls, normals, near) else 0)
    return code


@numba.njit(cache=True)
def simulate(tables, walls, normals, grid, gates, forward, dirs, x0, y0, speed, radius, ranges, offsets,
             turns, required, max_steps, record):
    """The population from the start (x0, y0) heading dirs[0]; ``ranges``: each sensor's ranges, the
    grid's reach the largest (one range: RangeSensors; two: TwoRangeSensors)."""
    ray_starts, ray_items, touch_starts, touch_items, gx0, gy0, cell, gnx, gny = grid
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
            s = _sense(x, y, j, dirs, ranges, offsets, walls, normals, ray_starts, ray_items,
                       _cell(x, y, gx0, gy0, cell, gnx, gny))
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
                c = _cell(x, y, gx0, gy0, cell, gnx, gny)
                if _touches(x, y, radius, walls, touch_items[touch_starts[c]:touch_starts[c + 1]]):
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


_announced = False


def announce_compile() -> None:
    """Say on stderr, in one line, that numba compiles the kernel now: once on a machine (and after
    an upgrade), seconds that would otherwise pass in silence. Later processes load it from
    numba's cache beside this file (or numba's user-wide cache where that folder is read-only)."""
    global _announced
    if _announced:
        return
    _announced = True
    try:  # numba's own cache index: no entry for this source means a compile
        cached = bool(simulate._cache._cache_file._load_index())
    except Exception:  # noqa: BLE001 - a numba without these internals: say nothing
        return
    if not cached:
        print("vehicle: compiling the training path with numba, once on this machine (several seconds); "
              "later runs load it from numba's cache", file=sys.stderr, flush=True)
