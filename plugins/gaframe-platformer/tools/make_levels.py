"""Writes the built-in .level files (run from this folder).

A level is 80 tiles (5 screens of 16) by 10 rows; the ground is the bottom two rows.
Features are placed by column so that each level can be read and changed here:
holes are at most 3 tiles wide (a jump covers about 2.5 tiles), walls at most 3 high
(a jump rises 3.4 tiles).
"""

from pathlib import Path

ROWS, COLS, GROUND = 10, 80, 8


def build(name, title, holes=(), walls=(), enemies=(), flag=76):
    grid = [["." for _ in range(COLS)] for _ in range(ROWS)]
    for r in range(GROUND, ROWS):
        for c in range(COLS):
            grid[r][c] = "#"
    for start, width in holes:
        for r in range(GROUND, ROWS):
            for c in range(start, start + width):
                grid[r][c] = "."
    for col, height in walls:
        for r in range(GROUND - height, GROUND):
            grid[r][col] = "#"
    for col, direction in enemies:
        grid[GROUND - 1][col] = "E" if direction < 0 else "e"
    for r in range(GROUND):
        grid[r][flag] = "F"
    grid[GROUND - 1][2] = "S"
    text = [f"; {title}"] + ["".join(row) for row in grid]
    Path("../gaframe_platformer/levels", f"{name}.level").write_text("\n".join(text) + "\n")


def main():
    build("default", "the default level, after the paper: five screens, ground with holes, walls of "
          "several heights, walking enemies, the flag pole at the end",
          holes=[(20, 2), (44, 2), (62, 2)], walls=[(12, 1), (34, 2), (55, 2), (70, 1)],
          enemies=[(28, -1), (50, -1), (67, -1)])
    build("gaps", "holes two and three tiles wide, some right behind a wall, one enemy in a pit between walls",
          holes=[(11, 2), (18, 3), (27, 3), (37, 2), (47, 3), (58, 3), (69, 2)],
          walls=[(17, 1), (26, 2), (42, 2), (46, 1), (52, 2), (57, 2)],
          enemies=[(44, -1), (64, 1)])
    build("walls", "walls up to three blocks high, a step and a ledge; holes and enemies between",
          holes=[(24, 2), (52, 2)], walls=[(10, 1), (16, 2), (17, 1), (30, 3), (38, 2), (45, 3), (58, 2),
                                             (59, 3), (66, 1), (71, 2)],
          enemies=[(20, -1), (41, -1), (63, -1)])
    build("gauntlet", "enemies pacing in boxes between walls, walls behind holes, enemies from both sides",
          holes=[(14, 2), (29, 3), (47, 3), (66, 2)],
          walls=[(9, 2), (18, 2), (24, 2), (28, 2), (35, 3), (41, 3), (46, 2), (53, 2), (60, 2), (65, 3)],
          enemies=[(21, -1), (33, 1), (38, -1), (50, 1), (56, -1), (62, 1), (72, -1)])

if __name__ == "__main__":
    main()
