"""Maps: a grid of wall blocks and road, a start and items in order.

File format (``*.map``): one line per row of the grid, one character per cell::

    #   a wall block
    .   road
    S   the start (exactly one), on road
    1-9 the items, on road, collected in this order (1, 2, ... with no gap)

Lines that begin with ``;`` are comments. Every row must be as long as the
first. The paper's maps are 20 x 10; other sizes load as well, with a warning. Every item
must be reachable from the start along the road: a map that breaks any of
these rules is refused with the line that breaks it.
"""

from __future__ import annotations

import warnings
from collections import deque
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gaframe import GaframeError, check_count, numbered_lines, read_data_file

BUILTIN = ("default", "rooms", "spiral")
#: A map's size limit a side, checked before anything is allocated (the paper's maps are 20 x 10).
MAX_SIDE = 256
MOVES = np.array([(-1, 0), (0, 1), (1, 0), (0, -1)], dtype=np.int64)  # up, right, down, left


@dataclass(frozen=True)
class MazeMap:
    name: str
    road: np.ndarray          # (H, W) bool
    start: tuple[int, int]    # (row, col)
    items: np.ndarray         # (I, 2) rows and cols, in order
    dist: np.ndarray          # (I, H, W) road distance to each item; -1 where unreachable

    @property
    def shape(self) -> tuple[int, int]:
        return self.road.shape  # type: ignore[return-value]

    def legs(self) -> list[int]:
        """Road distance of each leg: start -> item 1, item 1 -> item 2, ..."""
        points = [self.start, *map(tuple, self.items[:-1])]
        return [int(self.dist[i][p]) for i, p in enumerate(points)]

    def text(self) -> str:
        rows = [["." if ok else "#" for ok in row] for row in self.road]
        rows[self.start[0]][self.start[1]] = "S"
        for i, (r, c) in enumerate(self.items):
            rows[r][c] = str(i + 1)
        return "\n".join("".join(row) for row in rows) + "\n"


def distances(road: np.ndarray, target: tuple[int, int]) -> np.ndarray:
    """Road distance (moves) from every cell to ``target``; -1 where unreachable."""
    h, w = road.shape
    dist = np.full((h, w), -1, dtype=np.int64)
    dist[target] = 0
    queue = deque([target])
    while queue:
        r, c = queue.popleft()
        for dr, dc in MOVES:
            nr, nc = r + dr, c + dc
            if 0 <= nr < h and 0 <= nc < w and road[nr, nc] and dist[nr, nc] < 0:
                dist[nr, nc] = dist[r, c] + 1
                queue.append((nr, nc))
    return dist


def parse(text: str, where: str) -> MazeMap:
    rows: list[tuple[int, str]] = [(n, line) for n, line in numbered_lines(text) if not line.startswith(";")]
    while rows and not rows[-1][1].strip():
        rows.pop()
    if not rows:
        raise GaframeError(f"{where}: the map is empty")
    width = len(rows[0][1])
    check_count(len(rows), MAX_SIDE, "rows", where)
    check_count(width, MAX_SIDE, "columns", where)
    start, items = None, {}
    road = np.zeros((len(rows), width), dtype=bool)
    for r, (number, line) in enumerate(rows):
        if len(line) != width:
            raise GaframeError(f"{where}:{number}: row is {len(line)} cells wide; the first row is {width}")
        for c, ch in enumerate(line):
            if ch == "#":
                continue
            if ch not in ".S123456789":
                raise GaframeError(f"{where}:{number}: unknown cell {ch!r} in column {c + 1}; "
                                   f"cells are # . S and the items 1-9")
            road[r, c] = True
            if ch == "S":
                if start is not None:
                    raise GaframeError(f"{where}:{number}: a second start; a map has exactly one S")
                start = (r, c)
            elif ch != ".":
                if ch in items:
                    raise GaframeError(f"{where}:{number}: item {ch} appears twice")
                items[ch] = (r, c, number)
    if start is None:
        raise GaframeError(f"{where}: no start (S) on the map")
    if not items:
        raise GaframeError(f"{where}: no items (1-9) on the map")
    order = sorted(items)
    if order != [str(i) for i in range(1, len(order) + 1)]:
        raise GaframeError(f"{where}: items must be numbered 1 to {len(order)} with no gap, got {''.join(order)}")
    if (len(rows), width) != (10, 20):
        warnings.warn(f"{where}: the map is {width} x {len(rows)} cells; the paper's maps are 20 x 10 "
                      f"(it loads all the same)", stacklevel=2)
    item_rc = np.array([items[k][:2] for k in order], dtype=np.int64)
    dist = np.stack([distances(road, (int(r), int(c))) for r, c in item_rc])
    for i, k in enumerate(order):
        if dist[i][start] < 0:
            raise GaframeError(f"{where}:{items[k][2]}: item {k} cannot be reached from the start along the road")
    return MazeMap(Path(where).stem, road, start, item_rc, dist)


def generate(seed: int, items: int = 4, height: int = 10, width: int = 20, loops: int = 8) -> MazeMap:
    """A random maze (depth-first carving, then ``loops`` extra openings) with items far apart."""
    if not 1 <= items <= 9:
        raise GaframeError(f"maze: items must be in [1, 9], got {items}")
    rng = np.random.default_rng(seed)
    road = np.zeros((height, width), dtype=bool)
    cells = [(r, c) for r in range(1, height - 1, 2) for c in range(1, width - 1, 2)]
    first = cells[int(rng.integers(len(cells)))]
    road[first] = True
    stack = [first]
    while stack:
        r, c = stack[-1]
        nexts = [(r + 2 * dr, c + 2 * dc) for dr, dc in MOVES
                 if 0 < r + 2 * dr < height - 1 and 0 < c + 2 * dc < width - 1 and not road[r + 2 * dr, c + 2 * dc]]
        if not nexts:
            stack.pop()
            continue
        nr, nc = nexts[int(rng.integers(len(nexts)))]
        road[(r + nr) // 2, (c + nc) // 2] = road[nr, nc] = True
        stack.append((nr, nc))
    if width % 2 == 0:  # an even size leaves the last inner column uncarved: open half of it
        for r in range(1, height - 1):
            road[r, width - 2] = road[r, width - 3] and rng.random() < 0.5
    if height % 2 == 0:
        for c in range(1, width - 1):
            road[height - 2, c] = road[height - 3, c] and rng.random() < 0.5
    walls = [(r, c) for r in range(1, height - 1) for c in range(1, width - 1)
             if not road[r, c] and ((road[r - 1, c] and road[r + 1, c]) or (road[r, c - 1] and road[r, c + 1]))]
    for i in rng.permutation(len(walls))[:loops]:
        road[walls[i]] = True
    free = [tuple(p) for p in np.argwhere(road)]
    picks = [free[int(rng.integers(len(free)))]]
    for _ in range(items):  # each next point: the farthest of a few random candidates
        candidates = [free[int(i)] for i in rng.integers(len(free), size=6)]
        d = distances(road, picks[-1])
        picks.append(max(candidates, key=lambda p: (d[p], p)))
    if len(set(picks)) < len(picks):
        return generate(seed + 10_000, items, height, width, loops)
    text = MazeMap("generated", road, picks[0], np.array(picks[1:]), np.zeros(0)).text()
    return parse(text, f"generated-{seed}.map")


def load(spec: str, map_seed: int = 0, items: int = 4) -> MazeMap:
    """A built-in map by name, ``generated`` (with ``map_seed``), or a ``.map`` file by path."""
    if spec == "generated":
        return generate(map_seed, items)
    if spec.startswith("generated:") and spec[10:].isdigit():  # generated:7 is generated with map_seed 7
        return generate(int(spec[10:]), items)
    text, where = read_data_file(spec, package="gaframe_maze", folder="maps", suffix=".map", builtin=BUILTIN,
                                 what="map", also=("generated",))
    return parse(text, where)
