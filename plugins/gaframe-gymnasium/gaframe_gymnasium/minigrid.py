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

So n = 6, a table of 64 entries. Options, each off by default, add what a task needs:

- ``objects=true``: 3 bits a cell, telling apart what the 2 bits lump together as in the way:
  0 open, 1 wall, 2 key, 3 a closed or locked door, 4 goal, 5 lava, 6 a ball or box, 7 anything
  else (unseen). DoorKey's key and door are then not walls.
- ``carrying=true``: 1 bit, the agent holds something (MiniGrid shows what it carries in its own
  cell of the view, (3, 6)).
- ``direction=true``: 2 bits, the observation's ``direction`` (0 east, 1 south, 2 west, 3 north).

The bits go ahead, left, right, then carrying, then direction, the least significant. With
none of the three cells' memory, a table is a reactive policy: for LavaGapS5 none of the 64
tables of the default reaches the goal in all three of its layouts, and with ``direction`` one
does; DoorKey-5x5's 48 layouts need ``objects`` and ``carrying`` (docs/sparse.md).

The ``minigrid`` package registers the environments; the bridge imports it for an id that
starts with ``MiniGrid-``. It is not a dependency of gaframe-gymnasium: ``pip install minigrid``
(or the ``minigrid`` extra).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from gaframe import GaframeError

#: MiniGrid's object type indices (minigrid.core.constants.OBJECT_TO_IDX).
EMPTY, WALL, FLOOR, DOOR, KEY, BALL, BOX, GOAL, LAVA = 1, 2, 3, 4, 5, 6, 7, 8, 9
CLASSES = ("open", "blocked", "goal", "lava")
OBJECTS = ("open", "wall", "key", "door", "goal", "lava", "ball or box", "unseen")
CELLS = (("ahead", 3, 5), ("left", 2, 6), ("right", 4, 6))
DIRECTIONS = ("east", "south", "west", "north")


def cell_class(kind: int, state: int) -> int:
    if kind in (EMPTY, FLOOR) or (kind == DOOR and state == 0):
        return 0
    if kind == GOAL:
        return 2
    if kind == LAVA:
        return 3
    return 1


def object_class(kind: int, state: int) -> int:
    """``objects=true``'s 3 bits (see the module's docstring)."""
    if kind in (EMPTY, FLOOR) or (kind == DOOR and state == 0):
        return 0
    return {WALL: 1, KEY: 2, DOOR: 3, GOAL: 4, LAVA: 5, BALL: 6, BOX: 6}.get(kind, 7)


class MinigridCells:
    """The cells ahead, left and right of a MiniGrid agent, 2 bits each, or 3 with ``objects``; what it
    carries and the way it faces with ``carrying`` and ``direction`` (see the module's docstring)."""

    def __init__(self, env: Any, objects: bool = False, carrying: bool = False, direction: bool = False) -> None:
        for name, value in (("objects", objects), ("carrying", carrying), ("direction", direction)):
            if not isinstance(value, bool):
                raise GaframeError(f"perception 'minigrid-cells': {name} must be true or false, got {value!r}")
        space = getattr(env, "observation_space", None)
        image = getattr(space, "spaces", {}).get("image") if hasattr(space, "spaces") else None
        if image is None or tuple(image.shape)[:2] != (7, 7):
            raise GaframeError(f"perception 'minigrid-cells' reads a MiniGrid agent's 7 x 7 view (observation "
                               f"key 'image'); {getattr(env, 'id', 'this game')} observes {space}")
        if direction and "direction" not in getattr(space, "spaces", {}):
            raise GaframeError(f"perception 'minigrid-cells': direction=true reads the observation's 'direction', "
                               f"which {getattr(env, 'id', 'this game')} does not observe")
        self.objects, self.carrying, self.direction = objects, carrying, direction
        self.cell_bits = 3 if objects else 2
        self.n = 3 * self.cell_bits + int(carrying) + 2 * int(direction)
        self._classify = object_class if objects else cell_class
        self._names = OBJECTS if objects else CLASSES

    def __call__(self, observation: Any) -> int:
        image = np.asarray(observation["image"])
        classify, bits = self._classify, self.cell_bits
        code = 0
        for _, x, y in CELLS:
            code = code << bits | classify(int(image[x, y, 0]), int(image[x, y, 2]))
        if self.carrying:
            code = code << 1 | int(int(image[3, 6, 0]) not in (0, EMPTY))
        if self.direction:
            code = code << 2 | (int(observation["direction"]) & 3)
        return code

    def describe(self, code: int) -> str:
        code = int(code)
        words = []
        if self.direction:
            words.append(f"facing {DIRECTIONS[code & 3]}")
            code >>= 2
        if self.carrying:
            words.append("carrying" if code & 1 else "empty-handed")
            code >>= 1
        bits, mask = self.cell_bits, (1 << self.cell_bits) - 1
        cells = [f"{name} {self._names[(code >> (bits * (2 - i))) & mask]}" for i, (name, _, _) in enumerate(CELLS)]
        return ", ".join(cells + words[::-1])


# -- how far the goal still is: the shaping of ``minigrid-progress`` ---------------------------------------


def remaining(unwrapped: Any) -> float:
    """The fewest moves from the agent's cell to the goal, in MiniGrid's terms but turning aside: a move
    to a neighbouring open cell costs 1; through a closed door 2 (toggle, then move), a locked one only
    while holding a key of its colour; a key is picked up from a neighbouring cell (1) when the hands
    are empty; walls, lava, balls and boxes are in the way. ``inf`` where no plan reaches the goal (a key
    dropped out of reach, say). Small grids: a Dijkstra over (cell, key held, doors opened, keys taken)."""
    import heapq

    grid = unwrapped.grid
    width, height = grid.width, grid.height
    doors: dict[tuple[int, int], int] = {}
    keys: dict[tuple[int, int], int] = {}
    goals: set[tuple[int, int]] = set()
    blocked: set[tuple[int, int]] = set()
    colour: dict[tuple[int, int], str] = {}
    locked: dict[tuple[int, int], bool] = {}
    opened = 0
    for y in range(height):
        for x in range(width):
            cell = grid.get(x, y)
            if cell is None:
                continue
            kind = cell.type
            if kind == "door":
                doors[(x, y)] = len(doors)
                colour[(x, y)], locked[(x, y)] = cell.color, bool(cell.is_locked)
                if cell.is_open:
                    opened |= 1 << doors[(x, y)]
            elif kind == "key":
                keys[(x, y)] = len(keys)
                colour[(x, y)] = cell.color
            elif kind == "goal":
                goals.add((x, y))
            elif kind not in ("floor",):
                blocked.add((x, y))  # walls, lava, balls, boxes
    if not goals:
        return float("inf")
    if tuple(int(v) for v in unwrapped.agent_pos) in goals:
        return 0.0
    held = getattr(unwrapped, "carrying", None)
    held_colour = held.color if held is not None and held.type == "key" else None
    holding = -2 if held is None else -1 if held_colour is None else -3  # -3: a key brought in the hands
    start = (tuple(int(v) for v in unwrapped.agent_pos), holding, opened, 0)
    best = {start: 0}
    queue = [(0, start)]
    key_colours = {index: colour[at] for at, index in keys.items()}

    def held_key_colour(state_holding: int) -> str | None:
        if state_holding >= 0:
            return key_colours[state_holding]
        return held_colour if state_holding == -3 else None

    while queue:
        cost, state = heapq.heappop(queue)
        if cost > best.get(state, float("inf")):
            continue
        (x, y), hand, doors_open, taken = state
        for nx, ny in ((x + 1, y), (x - 1, y), (x, y + 1), (x, y - 1)):
            at = (nx, ny)
            if not (0 <= nx < width and 0 <= ny < height) or at in blocked:
                continue
            if at in goals:
                return float(cost + 1)
            step, new = 1, None
            if at in keys and not taken >> keys[at] & 1:
                if hand != -2:
                    continue  # a full hand cannot take it, and the key is in the way
                new = ((x, y), keys[at], doors_open, taken | 1 << keys[at])
            elif at in doors and not doors_open >> doors[at] & 1:
                if locked[at] and held_key_colour(hand) != colour[at]:
                    continue
                step, new = 2, (at, hand, doors_open | 1 << doors[at], taken)
            else:
                new = (at, hand, doors_open, taken)
            if cost + step < best.get(new, float("inf")):
                best[new] = cost + step
                heapq.heappush(queue, (cost + step, new))
    return float("inf")


class Remaining:
    """``remaining`` of the states an environment reaches, computed once per state (position, hand, grid)."""

    def __init__(self) -> None:
        self.known: dict[tuple, float] = {}

    def __call__(self, unwrapped: Any, key: tuple | None = None) -> float:
        if key is None:
            from gaframe_gymnasium.tree import state_key

            key = state_key(unwrapped)
        key = key[:1] + key[2:]  # the way the agent faces does not count
        value = self.known.get(key)
        if value is None:
            if len(self.known) > 100_000:  # a large grid's keys are hundreds of bytes each
                self.known.clear()
            value = self.known[key] = remaining(unwrapped)
        return value
