"""Levels: a tile grid with blocks, holes, enemies, a start and a flag pole.

File format (``*.level``): one line per row of tiles, top row first, one
character per tile::

    .   empty
    #   a solid block (ground, walls, platforms)
    S   the character's start (exactly one)
    E   an enemy, walking left at first
    e   an enemy, walking right at first
    F   the flag pole: the leftmost F's column is the goal

Lines that begin with ``;`` are comments. Every row must be as long as the
first. A hole is a column gap in the ground: an empty tile with no block
below it down to the bottom of the level; falling below the bottom row kills.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gaframe import GaframeError, check_count, numbered_lines, read_data_file

BUILTIN = ("default", "gaps", "walls", "gauntlet")
SCREEN = 16  # tiles per screen width; a level is 5 screens long
#: A level's size limits, checked before anything is allocated: the built-in levels are 80 x 10
#: with at most 8 enemies; 1,500 enemies took minutes a generation.
MAX_ROWS, MAX_COLUMNS, MAX_ENEMIES = 64, 1024, 64


@dataclass(frozen=True)
class Level:
    name: str
    solid: np.ndarray           # (rows, cols) bool
    start: tuple[int, int]      # (row, col) tile of the start
    enemies: np.ndarray         # (E, 3): row, col, direction (-1 or +1)
    flag: int                   # the flag pole's column
    enemy_speed: int = 1

    @property
    def shape(self) -> tuple[int, int]:
        return self.solid.shape  # type: ignore[return-value]

    @property
    def holes(self) -> np.ndarray:
        """(rows, cols) bool: the tiles of the pits, what the enemy sensor reports as holes.

        A pit is a run of columns whose bottom tile is empty; its tiles reach up
        to the ground surface beside it (the top of the lower of the two ground
        columns that bound it). The air above a pit is not a hole.
        """
        rows, cols = self.solid.shape
        column_solid = self.solid[::-1].cumprod(axis=0).sum(axis=0)  # ground height from the bottom
        pit = ~self.solid[-1]
        out = np.zeros((rows, cols), dtype=bool)
        for c in np.flatnonzero(pit):
            left = next((column_solid[x] for x in range(c - 1, -1, -1) if not pit[x]), 0)
            right = next((column_solid[x] for x in range(c + 1, cols) if not pit[x]), 0)
            depth = max(1, min(left, right) if left and right else max(left, right))
            out[rows - depth:, c] = ~self.solid[rows - depth:, c]
        return out

    def text(self) -> str:
        rows = [["#" if s else "." for s in row] for row in self.solid]
        for r in range(len(rows)):
            rows[r][self.flag] = "F" if not self.solid[r, self.flag] else "#"
        rows[self.start[0]][self.start[1]] = "S"
        for r, c, d in self.enemies:
            rows[r][c] = "E" if d < 0 else "e"
        return "\n".join("".join(row) for row in rows) + "\n"


def parse(text: str, where: str, enemy_speed: int = 1) -> Level:
    rows = [(n, line) for n, line in numbered_lines(text) if not line.startswith(";")]
    while rows and not rows[-1][1].strip():
        rows.pop()
    if len(rows) < 3:
        raise GaframeError(f"{where}: a level needs at least 3 rows, got {len(rows)}")
    width = len(rows[0][1])
    check_count(len(rows), MAX_ROWS, "rows", where)
    check_count(width, MAX_COLUMNS, "columns", where)
    check_count(sum(line.count("E") + line.count("e") for _, line in rows), MAX_ENEMIES, "enemies", where)
    solid = np.zeros((len(rows), width), dtype=bool)
    start, enemies, flags = None, [], []
    for r, (number, line) in enumerate(rows):
        if len(line) != width:
            raise GaframeError(f"{where}:{number}: row is {len(line)} tiles wide; the first row is {width}")
        for c, ch in enumerate(line):
            if ch == "#":
                solid[r, c] = True
            elif ch == "S":
                if start is not None:
                    raise GaframeError(f"{where}:{number}: a second start; a level has exactly one S")
                start = (r, c)
            elif ch in "Ee":
                enemies.append((r, c, -1 if ch == "E" else 1))
            elif ch == "F":
                flags.append(c)
            elif ch != ".":
                raise GaframeError(f"{where}:{number}: unknown tile {ch!r} in column {c + 1}; "
                                   f"tiles are . # S E e F")
    if start is None:
        raise GaframeError(f"{where}: no start (S) in the level")
    if not flags:
        raise GaframeError(f"{where}: no flag pole (F) in the level")
    flag = min(flags)
    if flag <= start[1]:
        raise GaframeError(f"{where}: the flag pole (column {flag + 1}) must be right of the start "
                           f"(column {start[1] + 1})")
    if not solid[start[0] + 1:, start[1]].any():
        raise GaframeError(f"{where}: the start (column {start[1] + 1}) stands over a hole")
    if solid[start]:
        raise GaframeError(f"{where}: the start is inside a block")
    return Level(Path(where).stem, solid, start, np.array(enemies, dtype=np.int64).reshape(-1, 3), flag,
                 enemy_speed)


def generate(seed: int, difficulty: int = 1, screens: int = 5, rows: int = 10) -> Level:
    """A seeded level: more holes, higher walls, more and faster enemies as difficulty rises (1-5)."""
    if not 1 <= difficulty <= 5:
        raise GaframeError(f"platformer: difficulty must be in [1, 5], got {difficulty}")
    rng = np.random.default_rng([seed, difficulty])
    cols = screens * SCREEN
    solid = np.zeros((rows, cols), dtype=bool)
    ground = rows - 2
    solid[ground:, :] = True
    flag = cols - 3
    c = 6
    enemies = []
    while c < flag - 4:
        c += int(rng.integers(4, 10 - difficulty))
        if c >= flag - 4:
            break
        kind = rng.choice(["hole", "wall", "enemy", "plain"],
                          p=np.array([1 + difficulty, 1 + difficulty, 1 + difficulty, 4.0]) / (7.0 + 3 * difficulty))
        if kind == "hole":
            width = int(rng.integers(1, 2 + min(difficulty - 1, 2)))  # 1; 1-2; 1-3 from difficulty 3
            solid[ground:, c:c + width] = False
            c += width
        elif kind == "wall":
            height = int(rng.integers(1, 2 + min(difficulty - 1, 2)))  # a jump clears 3 blocks
            solid[ground - height:ground, c] = True
            c += 1
        elif kind == "enemy":
            enemies.append((ground - 1, c, -1 if rng.random() < 0.7 else 1))
    speed = 1 if difficulty < 4 else 2
    level = Level("generated", solid, (ground - 1, 2), np.array(enemies, dtype=np.int64).reshape(-1, 3), flag, speed)
    return parse(level.text(), f"generated-d{difficulty}-s{seed}.level", enemy_speed=speed)


def load(spec: str, difficulty: int = 1, level_seed: int = 0) -> Level:
    """A built-in level by name, ``generated`` (``difficulty``, ``level_seed``), or a ``.level`` file."""
    if spec == "generated":
        return generate(level_seed, difficulty)
    if spec.startswith("generated:") and spec[10:].isdigit():  # generated:7 is generated with level_seed 7
        return generate(int(spec[10:]), difficulty)
    text, where = read_data_file(spec, package="gaframe_platformer", folder="levels", suffix=".level",
                                 builtin=BUILTIN, what="level", also=("generated",))
    return parse(text, where)
