"""The side-scroller: reach the flag pole without touching an enemy or falling into a hole.

A fixed time step, integer positions: episodes repeat exactly. Enemies wait
at their place until the character comes within one screen of them (the
scene scrolls them into view), then walk on their own; what they do after
that does not depend on the character, so their paths are computed once per
level and shared by every individual (``enemy_paths``). One decision per
tick (or an action series of m ticks). The step cap is
``3 x (flag distance) / speed`` ticks.

``rollout_batch`` plays the whole population with ``fast.py``, the same rule
functions compiled with numba.

A ``PlatformerEnv`` plays one level. Several levels (``--set level=default,gaps``) are the
kernel's: the spec names ``level`` as the scenario option, so the kernel builds one env per
level and combines their fitness by its own ``aggregate`` (mean or min).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

import numpy as np

from gaframe import Episode, Episodes, GaframeError, one_scenario
from gaframe_platformer import level as levels
from gaframe_platformer import physics as P
from gaframe_platformer.components import Controls, GridAhead, GridSensors
from gaframe_platformer.level import Level


def enemy_paths(lv: Level, ticks: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(ticks + 1, E) x, y and alive of every enemy, counted from its activation."""
    count = len(lv.enemies)
    xs = np.zeros((ticks + 1, count), np.int64)
    ys = np.zeros((ticks + 1, count), np.int64)
    alive = np.ones((ticks + 1, count), bool)
    bottom = lv.shape[0] * P.TILE
    for e, (r, c, d) in enumerate(lv.enemies):
        x, y = int(c) * P.TILE + (P.TILE - P.EW) // 2, (int(r) + 1) * P.TILE - P.EH
        vx, vy, live = int(d) * lv.enemy_speed, 0, True
        for t in range(ticks + 1):
            xs[t, e], ys[t, e], alive[t, e] = x, y, live
            if live:
                x, y, vy, _, hit = P.move(lv.solid, x, y, vx, vy, P.EW, P.EH)
                if hit:
                    vx = -vx
                if y >= bottom:
                    live = False
    return xs, ys, alive


class Reading(int):
    """grid12's code (a plain int to ``grid12``), and ``ahead``: grid14's two more bits, cast when
    asked from the state the code was read in."""

    def __new__(cls, code: int = 0, state: tuple = ()) -> Reading:  # (copied and pickled with its state)
        self = super().__new__(cls, code)
        self._state = state
        return self

    @property
    def ahead(self) -> int:
        return P.sense_ahead(*self._state)


class PlatformerEnv:
    """One level: built-in, ``generated`` (``difficulty``, ``level_seed``) or a ``.level`` path.

    Several levels: the kernel builds one env each.
    """

    def __init__(self, level: str = "default", difficulty: int = 1, level_seed: int = 0,
                 max_ticks: int = 0, actions: str = "walk") -> None:
        if isinstance(max_ticks, bool) or not isinstance(max_ticks, int) or not 0 <= max_ticks <= 10_000_000:
            raise GaframeError(f"platformer: max_ticks must be an integer in [0, 10,000,000] (0: automatic), "
                               f"got {max_ticks!r}")
        if isinstance(level_seed, bool) or not isinstance(level_seed, int) or level_seed < 0:
            raise GaframeError(f"platformer: level_seed must be an integer >= 0, got {level_seed!r}")
        if actions not in ("walk", "run"):
            raise GaframeError(f"platformer: actions must be 'walk' (left, right, jump, right + jump; k = 2) or "
                               f"'run' (those and four running ones; k = 3), got {actions!r}")
        self.actions = actions  # the codec reads it: k = 2 or 3
        self.level = lv = levels.load(one_scenario(level, "level", "platformer"), difficulty, level_seed)
        self.label = f"level {lv.name}"  # how reports name this scenario
        self.x0 = lv.start[1] * P.TILE + (P.TILE - P.CW) // 2
        self.goal = lv.flag * P.TILE - P.CW + 1  # the x at which the character touches the pole
        self.cap = max_ticks or 3 * (self.goal - self.x0) // P.SPEED
        self.ex, self.ey, self.ealive = enemy_paths(lv, self.cap)
        self.holes = np.ascontiguousarray(lv.holes)
        enemy_x0 = lv.enemies[:, 1] * P.TILE if len(lv.enemies) else np.zeros(0, np.int64)
        self.enemy_x0 = np.ascontiguousarray(enemy_x0, dtype=np.int64)

    # -- Gymnasium-style API ----------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: Mapping[str, Any] | None = None):
        lv = self.level
        self.x = self.x0
        self.y = (lv.start[0] + 1) * P.TILE - P.CH
        self.vy = 0
        self.on_ground = P.blocked(lv.solid, self.x, self.y + 1, P.CW, P.CH)
        self.t = 0
        self.max_x = self.x
        self.active = np.full(len(lv.enemies), -1, np.int64)
        self._activate()
        self.died = ""
        self.flag = False
        self._trail = None  # what frame.py drew of this episode so far
        return self._obs(), self._info()

    def _activate(self) -> None:
        waking = (self.active < 0) & (self.x + P.VIEW >= self.enemy_x0)
        self.active[waking] = self.t

    def _enemies(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        age = np.where(self.active >= 0, self.t - self.active, 0)
        idx = np.arange(len(self.active))
        return self.ex[age, idx], self.ey[age, idx], self.ealive[age, idx]

    def step(self, action: int):
        lv = self.level
        if P.ACTION_JUMP[action] and self.on_ground:
            self.vy = -P.JUMP
        self.x, self.y, self.vy, self.on_ground, _ = P.move(lv.solid, self.x, self.y, P.ACTION_VX[action],
                                                            self.vy, P.CW, P.CH)
        self.t += 1
        self.max_x = max(self.max_x, self.x)
        self._activate()
        if self.y >= lv.shape[0] * P.TILE:
            self.died = "hole"
        elif self.x >= self.goal:
            self.flag = True
        else:
            ex, ey, alive = self._enemies()
            for e in range(len(ex)):
                if alive[e] and P.overlaps(self.x, self.y, P.CW, P.CH, ex[e], ey[e], P.EW, P.EH):
                    self.died = "enemy"
                    break
        terminated = bool(self.died) or self.flag
        truncated = not terminated and self.t >= self.cap
        return self._obs(), 0.0, terminated, truncated, self._info()

    def _obs(self) -> Reading:
        ex, ey, alive = self._enemies()
        solid = self.level.solid
        return Reading(P.sense(solid, self.holes, self.x, self.y, ex, ey, alive),
                       (solid, self.holes, self.x, self.y, ex, ey, alive, self.on_ground))

    def _info(self) -> dict[str, Any]:
        progress = (self.max_x - self.x0) / (self.goal - self.x0)
        return {"x": self.x, "y": self.y, "progress": 1.0 if self.flag else min(progress, 1.0),
                "flag": self.flag, "died": self.died, "dead": bool(self.died), "ticks": self.t}

    # -- fast path and pictures -------------------------------------------------------------
    def supports_batch(self, perception: Any, codec: Any) -> bool:
        """Does ``rollout_batch`` play exactly this perception with this codec?

        The compiled ``simulate`` computes the 12-bit grid code itself (``physics.sense``,
        which ``GridSensors`` passes on unchanged; ``GridAhead``'s two more bits with
        ``physics.sense_ahead``, told apart by the table's 16,384 entries) and plays an action code as
        ``ACTION_VX`` and ``ACTION_JUMP`` (``Controls``, whose decode is the identity), so it
        answers True only for those two classes themselves: ``type(...) is``, not
        ``isinstance``, because a subclass may perceive or decode differently and is then
        played by the reference path. Neither class has options; the codec's decoding is
        compared too, in case an instance was given another. The kernel asks once, when it
        builds the problem.
        """
        codes = range(1 << codec.k) if type(codec) is Controls else ()
        return (type(perception) in (GridSensors, GridAhead) and type(codec) is Controls and codec.k <= 3
                and [codec.decode(c) for c in codes] == list(codes))

    behaviour_names = ("progress to the flag", "fell into a hole", "met an enemy")

    def behaviour(self, episodes: Episodes) -> np.ndarray:
        """How far each episode got toward the flag and how it ended (a hole, an enemy, or neither), for
        engines that rank by behaviour (novelty, MAP-Elites)."""
        info = episodes.info
        died = np.asarray(info["died"]).astype(str)
        return np.column_stack([np.clip(np.asarray(info["progress"], dtype=np.float64), 0.0, 1.0),
                                (died == "hole").astype(np.float64), (died == "enemy").astype(np.float64)])

    def rollout_batch(self, tables: np.ndarray, *, seed: int | None = None,
                      record_codes: bool = False) -> Episodes:
        from gaframe_platformer.fast import simulate

        lv = self.level
        n, entries = len(tables), np.shape(tables)[1]
        if entries not in (1 << GridSensors.n, 1 << GridAhead.n):
            raise GaframeError(f"platformer: the batch path plays tables of {1 << GridSensors.n} or "
                               f"{1 << GridAhead.n} entries (grid12, grid14), got {entries}")
        steps, xs, ys, max_x, flag, died, visited, codes = simulate(
            np.ascontiguousarray(tables, dtype=np.int64), lv.solid, self.holes, self.ex, self.ey, self.ealive,
            self.enemy_x0, self.x0, (lv.start[0] + 1) * P.TILE - P.CH, self.goal, self.cap,
            self.cap if record_codes else 0, entries == 1 << GridAhead.n)
        progress = np.where(flag, 1.0, np.minimum((max_x - self.x0) / (self.goal - self.x0), 1.0))
        names = np.array(["", "hole", "enemy"])
        info = {"x": xs, "y": ys, "progress": progress, "flag": flag, "died": names[died], "dead": died > 0,
                "ticks": steps}
        if record_codes:
            info["codes"] = codes
        return Episodes(steps=steps, reward=np.zeros(n), terminated=flag | (died > 0),
                        truncated=~(flag | (died > 0)), info=info, visited=visited)

    def render(self) -> np.ndarray:
        """The current state as an (H, W, 3) uint8 frame: the visible screen with blocks, holes, the flag pole, enemies and the character.
        Drawn with numpy (``frame.py``); call it after ``reset``."""
        from gaframe_platformer.frame import render

        return render(self)

    def replay_moments(self, episode: Episode) -> list[tuple[int, str]]:
        """The frames ``gaframe replay --filmstrip`` shows: around a move back and the jump after it (Figure 9)."""
        from gaframe_platformer.frame import moments

        return moments(self, episode)

    def draw(self, episodes: list[Episode], path: Path, envs: list[PlatformerEnv] | None = None) -> None:
        """One panel per episode, on the level of its own env (``envs[i]`` played ``episodes[i]``)."""
        from gaframe_platformer.picture import draw_runs

        draw_runs(episodes, Path(path), [self] * len(episodes) if envs is None else list(envs))
