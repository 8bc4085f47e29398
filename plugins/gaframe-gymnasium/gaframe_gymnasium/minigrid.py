"""``minigrid-cells``: a MiniGrid agent sees the cells ahead of it, to its left and to its right.

MiniGrid's observation is a Dict whose ``image`` is the agent's 7 x 7 view, turned so the
agent stands at column 3 of the bottom row facing up; each cell holds (object type,
colour, state). This perception reads three cells of it, the one ahead (3, 5), left
(2, 6) and right (4, 6), and gives each 2 bits, ahead in the most significant:

=====  ==========================================================================
bits   the cell holds
=====  ==========================================================================
00     nothing in the way: empty, floor, an open door
01     something in the way: a wall, a closed or locked door, a key, ball or box
10     the goal
11     lava
=====  ==========================================================================

So n = 6, a table of 64 entries. The ``minigrid`` package registers the environments; the
bridge imports it for an id that starts with ``MiniGrid-``. It is not a dependency of
gaframe-gymnasium: ``pip install minigrid`` (or the ``minigrid`` extra).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from gaframe import GaframeError

#: MiniGrid's object type indices (minigrid.core.constants.OBJECT_TO_IDX).
EMPTY, WALL, FLOOR, DOOR, GOAL, LAVA = 1, 2, 3, 4, 8, 9
CLASSES = ("open", "blocked", "goal", "lava")
CELLS = (("ahead", 3, 5), ("left", 2, 6), ("right", 4, 6))


def cell_class(kind: int, state: int) -> int:
    if kind in (EMPTY, FLOOR) or (kind == DOOR and state == 0):
        return 0
    if kind == GOAL:
        return 2
    if kind == LAVA:
        return 3
    return 1


class MinigridCells:
    """The cells ahead, left and right of a MiniGrid agent, 2 bits each (see the module's docstring)."""

    n = 6

    def __init__(self, env: Any) -> None:
        space = getattr(env, "observation_space", None)
        image = getattr(space, "spaces", {}).get("image") if hasattr(space, "spaces") else None
        if image is None or tuple(image.shape)[:2] != (7, 7):
            raise GaframeError(f"perception 'minigrid-cells' reads a MiniGrid agent's 7 x 7 view (observation "
                               f"key 'image'); {getattr(env, 'id', 'this game')} observes {space}")

    def __call__(self, observation: Any) -> int:
        image = np.asarray(observation["image"])
        code = 0
        for _, x, y in CELLS:
            code = code << 2 | cell_class(int(image[x, y, 0]), int(image[x, y, 2]))
        return code

    def describe(self, code: int) -> str:
        return ", ".join(f"{name} {CLASSES[(int(code) >> (4 - 2 * i)) & 3]}" for i, (name, _, _) in enumerate(CELLS))
