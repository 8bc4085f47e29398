"""The game's rules as plain integer arithmetic, one function per rule.

The same functions serve the reference game (``env.PlatformerEnv``, run as
Python) and the training path (``fast.py`` compiles these very functions,
``simulate`` included, with numba), so the two cannot drift apart;
``tests/test_batch_contract.py`` checks that they agree anyway, column for
column (``simulate`` returns the final x and y, as the reference's last info
does). Everything the compiled code uses lives in this one file, so numba's
cache, which is keyed by the file, is never stale.

Units: a tile is 16 units; y grows downwards. The character is a 12 x 14
box and walks 3 units a tick (runs 5, with ``actions=run``). A jump starts with an upward speed of 11;
gravity (1 per tick) applies before each move, so the jump rises
10 + 9 + ... + 1 = 55 units (3.4 tiles: a wall of 3 blocks can be cleared)
and stays in the air about 21 ticks, about 63 units (4 tiles) forwards; a
fall is at most 12 units a tick, less than a tile. Enemies are 14 x 14
boxes that walk 1 unit a tick (2 on hard generated levels), turn round at
blocks and fall into holes. A level's left and right edges are walls; below
the bottom row is a fall to death.
"""

import numpy as np

TILE = 16
CW, CH = 12, 14       # character box
EW, EH = 14, 14       # enemy box
SPEED = 3
RUN_SPEED = 5         # the running actions' speed (``actions=run``)
JUMP = 11
GRAVITY = 1
MAX_FALL = 12
VIEW = 16 * TILE      # an enemy starts walking when the character is one screen away

# sensor cells (row offset, column offset) around the character's tile, most significant bit first
ENEMY_CELLS = ((-1, -1), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1))   # 7 bits: UL UR L R DL D DR
WALL_CELLS = ((-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1))                     # 5 bits: UL U UR L R
ENEMY_NAMES = ("up-left", "up-right", "left", "right", "down-left", "down", "down-right")
WALL_NAMES = ("up-left", "up", "up-right", "left", "right")
AHEAD_CELLS = ((0, 2), (1, 2))  # grid14's look-ahead: an enemy or a hole in either, two columns right
# action code -> (horizontal speed, jump). Codes 0-3 walk (``actions=walk``, the default, k = 2);
# ``actions=run`` adds 4-7, running (k = 3): the codes 0-3 play the same in both
ACTION_VX = (-SPEED, SPEED, 0, SPEED, -RUN_SPEED, RUN_SPEED, -RUN_SPEED, RUN_SPEED)
ACTION_JUMP = (0, 0, 1, 1, 0, 0, 1, 1)
WALK_NAMES = ("left", "right", "jump", "right + jump")
RUN_NAMES = WALK_NAMES + ("run left", "run right", "run left + jump", "run right + jump")
VX = np.array(ACTION_VX, dtype=np.int64)
JUMPS = np.array(ACTION_JUMP, dtype=np.int64)


def blocked(solid, x, y, w, h):
    """Does the box (x, y, w, h) overlap a block or a side edge of the level?"""
    rows, cols = solid.shape
    for r in range(y // TILE, (y + h - 1) // TILE + 1):
        for c in range(x // TILE, (x + w - 1) // TILE + 1):
            if c < 0 or c >= cols:
                return True
            if 0 <= r < rows and solid[r, c]:
                return True
    return False


def move(solid, x, y, vx, vy, w, h):
    """One tick of motion: horizontal, then gravity and vertical. -> x, y, vy, on_ground, hit_side."""
    hit = False
    nx = x + vx
    if vx != 0 and blocked(solid, nx, y, w, h):
        hit = True
        nx = ((nx + w - 1) // TILE) * TILE - w if vx > 0 else (nx // TILE + 1) * TILE
    vy = min(vy + GRAVITY, MAX_FALL)
    ny = y + vy
    on_ground = False
    if blocked(solid, nx, ny, w, h):
        if vy > 0:
            ny = ((ny + h - 1) // TILE) * TILE - h
            on_ground = True
        else:
            ny = (ny // TILE + 1) * TILE
        vy = 0
    return nx, ny, vy, on_ground, hit


def overlaps(ax, ay, aw, ah, bx, by, bw, bh):
    return ax < bx + bw and bx < ax + aw and ay < by + bh and by < ay + ah


def sense(solid, holes, x, y, ex, ey, alive):
    """The 12-bit perception: 7 enemy-or-hole bits, then 5 wall bits."""
    rows, cols = solid.shape
    cr = (y + CH // 2) // TILE
    cc = (x + CW // 2) // TILE
    code = 0
    for i in range(7):
        r, c = cr + ENEMY_CELLS[i][0], cc + ENEMY_CELLS[i][1]
        bit = 0
        if r >= rows:
            bit = 1
        elif 0 <= r and 0 <= c < cols and holes[r, c]:
            bit = 1
        else:
            for e in range(ex.shape[0]):
                if alive[e] and overlaps(c * TILE, r * TILE, TILE, TILE, ex[e], ey[e], EW, EH):
                    bit = 1
                    break
        code = code * 2 + bit
    for i in range(5):
        r, c = cr + WALL_CELLS[i][0], cc + WALL_CELLS[i][1]
        bit = 0
        if c < 0 or c >= cols:
            bit = 1
        elif 0 <= r < rows and solid[r, c]:
            bit = 1
        code = code * 2 + bit
    return code


def danger(solid, holes, r, c, ex, ey, alive):
    """An enemy or a hole in cell (r, c), or below the level's bottom: one enemy-or-hole bit."""
    rows, cols = solid.shape
    if r >= rows:
        return 1
    if 0 <= r and 0 <= c < cols and holes[r, c]:
        return 1
    for e in range(ex.shape[0]):
        if alive[e] and overlaps(c * TILE, r * TILE, TILE, TILE, ex[e], ey[e], EW, EH):
            return 1
    return 0


def sense_ahead(solid, holes, x, y, ex, ey, alive, on_ground):
    """grid14's two bits after grid12's: danger two columns right (``AHEAD_CELLS``), then on the ground."""
    cr = (y + CH // 2) // TILE
    cc = (x + CW // 2) // TILE
    bit = 0
    for i in range(2):
        if danger(solid, holes, cr + AHEAD_CELLS[i][0], cc + AHEAD_CELLS[i][1], ex, ey, alive) == 1:
            bit = 1
    return bit * 2 + (1 if on_ground else 0)


def simulate(tables, solid, holes, ex, ey, ealive, enemy_x0, x0, y0, goal, cap, record, ahead=False):
    """A whole population, one individual after another: the training path (compiled by fast.py).

    ``ahead``: grid14's codes (grid12's, then ``sense_ahead``'s two bits)."""
    n, _, m = tables.shape
    count = ex.shape[1]
    bottom = solid.shape[0] * TILE
    steps = np.zeros(n, np.int64)
    xs = np.zeros(n, np.int64)
    ys = np.zeros(n, np.int64)
    max_xs = np.zeros(n, np.int64)
    flags = np.zeros(n, np.bool_)
    died = np.zeros(n, np.int64)  # 0 alive, 1 hole, 2 enemy
    visited = np.zeros((n, tables.shape[1]), np.bool_)
    codes = np.full((n, max(record, 1)), -1, np.int64)
    cur_x = np.zeros(count, np.int64)
    cur_y = np.zeros(count, np.int64)
    cur_alive = np.zeros(count, np.bool_)
    for i in range(n):
        x, y, vy, t, max_x = x0, y0, 0, 0, x0
        on_ground = blocked(solid, x, y + 1, CW, CH)
        active = np.full(count, -1, np.int64)
        for e in range(count):
            if active[e] < 0 and x + VIEW >= enemy_x0[e]:
                active[e] = t
        done = False
        while not done:
            for e in range(count):
                age = t - active[e] if active[e] >= 0 else 0
                cur_x[e], cur_y[e], cur_alive[e] = ex[age, e], ey[age, e], ealive[age, e]
            s = sense(solid, holes, x, y, cur_x, cur_y, cur_alive)
            if ahead:
                s = s * 4 + sense_ahead(solid, holes, x, y, cur_x, cur_y, cur_alive, on_ground)
            visited[i, s] = True
            for a in range(m):
                if record > 0:
                    codes[i, t] = s
                act = tables[i, s, a]
                if JUMPS[act] == 1 and on_ground:
                    vy = -JUMP
                x, y, vy, on_ground, _ = move(solid, x, y, VX[act], vy, CW, CH)
                t += 1
                if x > max_x:
                    max_x = x
                for e in range(count):
                    if active[e] < 0 and x + VIEW >= enemy_x0[e]:
                        active[e] = t
                if y >= bottom:
                    died[i] = 1
                elif x >= goal:
                    flags[i] = True
                else:
                    for e in range(count):
                        age = t - active[e] if active[e] >= 0 else 0
                        if ealive[age, e] and ex[age, e] < x + CW and x < ex[age, e] + EW and \
                                ey[age, e] < y + CH and y < ey[age, e] + EH:
                            died[i] = 2
                            break
                if died[i] > 0 or flags[i] or t >= cap:
                    done = True
                    break
        steps[i], xs[i], ys[i], max_xs[i] = t, x, y, max_x
    return steps, xs, ys, max_xs, flags, died, visited, codes
