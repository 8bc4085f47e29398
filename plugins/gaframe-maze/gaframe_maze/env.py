"""The map navigator: collect the items in order, knowing only the direction of the next.

The character moves up, right, down or left along the road; a move into a
wall (or off the map) leaves it where it is. Each item is one episode in the
paper's sense: it starts where the last one ended and ends when the
character steps on the item (collected) or after ``steps_per_item`` moves
(missed); then the next item is the target. The Gymnasium episode is the
whole run through the items. Collecting an item interrupts the action series
being played (``info["interrupt"]``), so the next decision sees the new
target. The default per-item cap is ``max(40, 3 x the longest leg)`` of the
map's road distances.

``rollout_batch`` plays the whole population at once, in lockstep, with
numpy; ``tests/test_game.py`` checks that it matches this class step for step.

A ``MazeEnv`` plays one map. Several maps (``--set map=default,rooms``) are the kernel's:
the spec names ``map`` as the scenario option, so the kernel builds one env per map and
combines their fitness by its own ``aggregate`` (mean or min).
"""

from __future__ import annotations

import weakref
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from gaframe import Episode, Episodes, GaframeError, one_scenario
from gaframe_maze import maze_map
from gaframe_maze.components import ItemDirection, ItemDirectionWalls, Moves
from gaframe_maze.maze_map import MOVES


class Position(tuple):
    """(row, col, item row, item col), as a plain tuple; ``road`` is the map's road with a wall border,
    for perceptions that read the walls around the character on the map it is on."""

    def __new__(cls, values=(), road: np.ndarray | None = None) -> Position:
        self = super().__new__(cls, values)
        self.road = road
        return self


class MazeEnv:
    """One map: built-in, ``generated`` (``map_seed``, ``items``) or a ``.map`` path.

    Several maps: the kernel builds one env each.
    """

    def __init__(self, map: str = "default", map_seed: int = 0, items: int = 4, steps_per_item: int = 0) -> None:
        if (isinstance(steps_per_item, bool) or not isinstance(steps_per_item, int)
                or not 0 <= steps_per_item <= 1_000_000):
            raise GaframeError(f"maze: steps_per_item must be an integer in [0, 1,000,000] (0: automatic), "
                               f"got {steps_per_item!r}")
        if isinstance(map_seed, bool) or not isinstance(map_seed, int) or map_seed < 0:
            raise GaframeError(f"maze: map_seed must be an integer >= 0, got {map_seed!r}")
        self.map = maze_map.load(one_scenario(map, "map", "maze"), map_seed, items)
        self.label = f"map {self.map.name}"  # how reports name this scenario
        self.cap = steps_per_item or max(40, 3 * max(self.map.legs()))
        self._bordered = np.pad(np.asarray(self.map.road, dtype=bool), 1)  # for Position.road
        # credit(episodes): once an engine asks for it, rollout_batch counts each entry's legs as it plays
        # (``_track``); until then it keeps only a weak reference to the batch it played last (``_last``)
        self._track = False
        self._last: tuple[Episodes, Any] | None = None
        self._credit: tuple[Episodes, np.ndarray] | None = None

    # -- Gymnasium-style API ----------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: Mapping[str, Any] | None = None):
        self.r, self.c = self.map.start
        self.k = 0
        self.collected = 0
        self.closeness = 0.0
        self.t_item = 0
        self.t = 0
        self._start_item()
        self._trails = None  # what frame.py drew of this episode so far
        return self._obs(), self._info(False)

    def _start_item(self) -> None:
        while self.k < len(self.map.items) and (self.r, self.c) == tuple(self.map.items[self.k]):
            self.collected += 1  # standing on the next item already
            self.k += 1
        if self.k < len(self.map.items):
            self.d0 = self.best = int(self.map.dist[self.k][self.r, self.c])
        self.t_item = 0

    def step(self, action: int):
        h, w = self.map.shape
        dr, dc = MOVES[action]
        nr, nc = self.r + dr, self.c + dc
        if 0 <= nr < h and 0 <= nc < w and self.map.road[nr, nc]:
            self.r, self.c = int(nr), int(nc)
        self.t += 1
        self.t_item += 1
        self.best = min(self.best, int(self.map.dist[self.k][self.r, self.c]))
        interrupt = got = (self.r, self.c) == tuple(self.map.items[self.k])
        if got:
            self.collected += 1
            self.k += 1
            self._start_item()
        elif self.t_item >= self.cap:
            self.closeness += (self.d0 - self.best) / self.d0
            self.k += 1
            interrupt = True
            self._start_item()
        terminated = self.k >= len(self.map.items)
        return self._obs(), float(got), terminated, False, self._info(interrupt)

    def _obs(self) -> Position:
        k = min(self.k, len(self.map.items) - 1)
        tr, tc = self.map.items[k]
        return Position((self.r, self.c, int(tr), int(tc)), self._bordered)

    def _info(self, interrupt: bool) -> dict[str, Any]:
        return {"row": self.r, "col": self.c, "item": self.k, "items": len(self.map.items),
                "collected": self.collected, "closeness": self.closeness, "interrupt": interrupt}

    # -- fast path and pictures -------------------------------------------------------------
    def supports_batch(self, perception: Any, codec: Any) -> bool:
        """Does ``rollout_batch`` play exactly this perception with this codec?

        The lockstep numpy code computes the item-direction code itself (``ItemDirection``:
        the sign bits of dx, then of dy; ``ItemDirectionWalls`` adds the four wall bits, told
        apart by the table's 256 entries) and moves by ``MOVES[code]`` (``Moves``, whose
        decode is the identity), so it answers True only for those two classes themselves:
        ``type(...) is``, not ``isinstance``, because a subclass may perceive or decode
        differently and is then played by the reference path. Neither class has options;
        the codec's decoding is compared too, in case an instance was given another. The
        kernel asks once, when it builds the problem.
        """
        return (type(perception) in (ItemDirection, ItemDirectionWalls) and type(codec) is Moves
                and [codec.decode(c) for c in range(len(MOVES))] == list(range(len(MOVES))))

    behaviour_names = ("row", "column", "share of the items collected")

    def behaviour(self, episodes: Episodes) -> np.ndarray:
        """Where each episode ended and how far it got: the final cell (row and column scaled to [0, 1])
        and the share of the items collected, for engines that rank by behaviour (novelty, MAP-Elites)."""
        height, width = np.asarray(self.map.road).shape
        info = episodes.info
        return np.column_stack([np.asarray(info["row"], dtype=np.float64) / max(1, height - 1),
                                np.asarray(info["col"], dtype=np.float64) / max(1, width - 1),
                                np.asarray(info["collected"], dtype=np.float64)
                                / np.maximum(1, np.asarray(info["items"], dtype=np.float64))])

    def credit(self, episodes: Episodes) -> np.ndarray | None:
        """For an engine that wants credit: of each entry, the share of the items whose leg read it that were
        collected (the paper's episodes: an item's leg is the steps from the last item to this one); NaN at
        entries the table never read. An entry that only legs ending on their item read has credit 1; one read
        on the way to an item missed is to blame. Given for episodes ``rollout_batch`` played; others (the
        reference path) get the kernel's credit (None).

        The first call replays its batch with the legs counted; every later batch counts them as it plays."""
        if self._credit is not None and self._credit[0] is episodes:
            return self._credit[1]
        if self._last is None or self._last[0] is not episodes:
            return None
        tables = self._last[1]()  # the caller holds the tables it just had played
        if tables is None:
            return None
        self._track = True
        _, credit = self._play(tables)
        return credit

    def __getstate__(self) -> dict[str, Any]:
        """A copy (pickled, for a worker) without the last batch: its weak reference cannot be pickled."""
        state = self.__dict__.copy()
        state["_last"] = state["_credit"] = None
        return state

    def rollout_batch(self, tables: np.ndarray, *, seed: int | None = None) -> Episodes:
        episodes, credit = self._play(tables)
        self._credit = None if credit is None else (episodes, credit)
        self._last = None if credit is not None else (episodes, _weak(tables))
        return episodes

    def _play(self, tables: np.ndarray) -> tuple[Episodes, np.ndarray | None]:
        """The whole batch in lockstep; with ``_track``, each entry's credit (see :meth:`credit`) beside."""
        mp, cap = self.map, self.cap
        tables = np.asarray(tables, dtype=np.int64)
        n, entries, m = tables.shape
        walls = entries == 1 << ItemDirectionWalls.n  # the perception with the walls around (n = 8)
        count = len(mp.items)
        h, w = mp.shape
        r = np.full(n, mp.start[0], np.int64)
        c = np.full(n, mp.start[1], np.int64)
        k = np.zeros(n, np.int64)
        ptr = np.zeros(n, np.int64)
        code = np.zeros(n, np.int64)
        t_item = np.zeros(n, np.int64)
        steps = np.zeros(n, np.int64)
        collected = np.zeros(n, np.int64)
        reward = np.zeros(n)  # items collected by a step; not those stood on when their leg begins
        interrupt = np.zeros(n, bool)  # the last step's: an item collected or missed
        closeness = np.zeros(n)
        visited = np.zeros((n, tables.shape[1]), bool)
        track = self._track
        if track:  # per entry: read in the current leg; legs that read it; of those, legs collected
            leg = np.zeros((n, entries), bool)
            legs = np.zeros((n, entries), np.int32)
            good = np.zeros((n, entries), np.int32)
        d0 = np.full(n, mp.dist[0][mp.start], np.int64)
        best = d0.copy()
        road = np.pad(mp.road, 1)  # a wall border: moves off the map are bumps
        enc = np.array([0, 1, 2])  # sign -> bits: 0 -> 00, +1 -> 01, -1 -> 10
        active = np.arange(n)
        while active.size:
            i = active
            decide = i[ptr[i] == 0]
            tr, tc = mp.items[k[decide], 0], mp.items[k[decide], 1]
            code[decide] = enc[np.sign(tc - c[decide])] * 4 + enc[np.sign(tr - r[decide])]
            if walls:
                rd, cd = r[decide] + 1, c[decide] + 1
                code[decide] = (code[decide] << 4 | (~road[rd - 1, cd]) << 3 | (~road[rd, cd + 1]) << 2
                                | (~road[rd + 1, cd]) << 1 | (~road[rd, cd - 1]))
            visited[decide, code[decide]] = True
            if track:
                leg[decide, code[decide]] = True
            move = MOVES[tables[i, code[i], ptr[i]]]
            nr, nc = r[i] + move[:, 0], c[i] + move[:, 1]
            ok = road[nr + 1, nc + 1]
            r[i] = np.where(ok, nr, r[i])
            c[i] = np.where(ok, nc, c[i])
            steps[i] += 1
            t_item[i] += 1
            ptr[i] = (ptr[i] + 1) % m
            best[i] = np.minimum(best[i], mp.dist[k[i], r[i], c[i]])
            hit = (r[i] == mp.items[k[i], 0]) & (c[i] == mp.items[k[i], 1])
            missed = ~hit & (t_item[i] >= cap)
            collected[i[hit]] += 1
            reward[i[hit]] += 1.0
            interrupt[i] = hit | missed
            gone = i[missed]
            closeness[gone] += (d0[gone] - best[gone]) / d0[gone]
            switched = i[hit | missed]
            if track and switched.size:  # legs that end: each entry they read counted, and credited if collected
                legs[switched] += leg[switched]
                won = i[hit]
                good[won] += leg[won]
                leg[switched] = False
            k[switched] += 1
            t_item[switched] = 0
            ptr[switched] = 0
            while switched.size:  # standing on the next item already
                live = switched[k[switched] < count]
                on = live[(r[live] == mp.items[k[live], 0]) & (c[live] == mp.items[k[live], 1])]
                collected[on] += 1
                k[on] += 1
                d0[live] = best[live] = mp.dist[np.minimum(k[live], count - 1), r[live], c[live]]
                switched = on
            active = i[k[i] < count]
        episodes = Episodes(
            steps=steps, reward=reward, terminated=np.ones(n, bool),
            truncated=np.zeros(n, bool),
            info={"row": r, "col": c, "item": k, "items": np.full(n, count), "collected": collected,
                  "closeness": closeness, "interrupt": interrupt},
            visited=visited,
        )
        if not track:
            return episodes, None
        with np.errstate(invalid="ignore", divide="ignore"):
            return episodes, np.where(legs > 0, good / legs, np.nan)

    def render(self) -> np.ndarray:
        """The current state as an (H, W, 3) uint8 frame: the map, the items, each item's trail and the character.
        Drawn with numpy (``frame.py``); call it after ``reset``."""
        from gaframe_maze.frame import render

        return render(self)

    def replay_moments(self, episode: Episode) -> list[tuple[int, str]]:
        """The frames ``gaframe replay --filmstrip`` shows: the step that ends each item's episode."""
        from gaframe_maze.frame import moments

        return moments(episode)

    def draw(self, episodes: list[Episode], path: Path, envs: list[MazeEnv] | None = None) -> None:
        """One panel per episode, on the map of its own env (``envs[i]`` played ``episodes[i]``)."""
        from gaframe_maze.picture import draw_paths

        draw_paths(episodes, Path(path), [self] * len(episodes) if envs is None else list(envs))


def _weak(tables: Any) -> Any:
    """A weak reference to the tables a batch played (an array); one that gives None where there can be none."""
    try:
        return weakref.ref(tables)
    except TypeError:
        return lambda: None
