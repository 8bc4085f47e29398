"""MiniGrid's batch path: the tables of a population walk one tree of episodes per start.

A static MiniGrid environment (its ``step`` draws nothing at random: Empty, LavaGap, DoorKey,
LavaCrossing, ...; ``STATIC``) plays the same episode from the same state with the same actions.
A table plays one action per perception code, so an episode is fixed by its start and by the
table's entries along the way. The bridge keeps a tree per start (the state ``reset`` reaches,
whichever seed led there): a node is a state an episode reached, its children the states each
action leads to. A table walks the tree, and the environment is stepped only where the tree has
no child yet for the table's action (after replaying the path from the start, if the environment
is elsewhere). Tables that agree on the entries an episode reads share it: a converged population
costs a walk, not a game.

A state that comes again on the way is a loop: the table would go round it until the step cap
(``min(cap, max_steps)``) with no reward, so the node ends the episode there at once.

The episodes are the reference path's, exactly: the same steps, reward, terminated, truncated,
last reward and visited entries (``tests/test_bridge_minigrid.py`` compares both on random
tables of several environments).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from gaframe import Episodes

#: MiniGrid environments whose step draws nothing at random (their name after ``MiniGrid-``
#: starts so): the same state and action always give the same next state.
STATIC = ("Empty", "LavaGap", "DoorKey", "LavaCrossing", "SimpleCrossing", "FourRooms", "Unlock",
          "UnlockPickup", "BlockedUnlockPickup", "KeyCorridor", "MultiRoom", "LockedRoom", "DistShift")
#: Nodes kept across all starts; past it the trees are dropped and grown again.
MAX_NODES = 2_000_000


def is_minigrid(env_id: str) -> bool:
    """A MiniGrid environment's id (``MiniGrid-...``, with or without a namespace)."""
    return env_id.rpartition("/")[2].startswith("MiniGrid-")


def is_static(env_id: str) -> bool:
    return is_minigrid(env_id) and env_id.rpartition("/")[2][len("MiniGrid-"):].startswith(STATIC)


def state_key(unwrapped: Any) -> tuple:
    """Everything a static MiniGrid step depends on: where the agent is and faces, what it carries and
    the grid (MiniGrid's step count only decides the truncation and the goal's reward)."""
    carrying = unwrapped.carrying
    return (tuple(int(v) for v in unwrapped.agent_pos), int(unwrapped.agent_dir),
            None if carrying is None else tuple(carrying.encode()), unwrapped.grid.encode().tobytes())


class _Tree:
    """One start's episodes. Node i: the perception's ``code`` there (-1 where the episode ended), the
    ``reward`` of the step that led there, ``end`` (0 playing on, 1 terminated, 2 truncated), its
    ``parent`` and the ``action`` from it, its ``depth`` and ``key``, and ``children`` by action."""

    def __init__(self, code: int, key: tuple, remaining: float) -> None:
        self.code, self.reward, self.end = [code], [0.0], [0]
        self.remaining = [remaining]  # MiniGrid's moves left to the goal there (minigrid.remaining)
        self.final: dict[int, int] = {}  # a loop's end: the node of the cycle the cap falls on
        self.parent, self.action, self.depth = [-1], [-1], [0]
        self.keys = [key]
        self.children: list[dict[int, int]] = [{}]

    def __len__(self) -> int:
        return len(self.code)

    def add(self, parent: int, action: int, code: int, reward: float, end: int, key: tuple | None,
            remaining: float) -> int:
        node = len(self.code)
        self.code.append(code)
        self.remaining.append(remaining)
        self.reward.append(reward)
        self.end.append(end)
        self.parent.append(parent)
        self.action.append(action)
        self.depth.append(self.depth[parent] + 1)
        self.keys.append(key)
        self.children.append({})
        self.children[parent][action] = node
        return node

    def path(self, node: int) -> list[int]:
        """The actions from the start to ``node``."""
        actions = []
        while node > 0:
            actions.append(self.action[node])
            node = self.parent[node]
        return actions[::-1]

    def loops(self, node: int, key: tuple) -> int:
        """The ancestor of ``node`` (or ``node`` itself) whose state ``key`` is, else -1."""
        while node >= 0:
            if self.keys[node] == key:
                return node
            node = self.parent[node]
        return -1

    def at_cap(self, parent: int, again: int, cap: int) -> int:
        """The loop from ``again`` round to ``parent`` and back: the node of it the episode is at when the
        cap cuts it (depth ``cap``)."""
        first, length = self.depth[again], self.depth[parent] + 1 - self.depth[again]
        depth = first + (cap - first) % length
        node = parent
        while self.depth[node] > depth:
            node = self.parent[node]
        return node


class EpisodeTrees:
    """The trees of one environment (``GymEnv``), kept across generations."""

    def __init__(self, env: Any, perception: Any, cap: int, remaining: Any = None) -> None:
        self.env, self.perception = env, perception
        self.remaining = remaining  # minigrid.Remaining, or None (no "remaining" columns)
        self.unwrapped = env.unwrapped
        self.cap = min(int(cap), int(getattr(self.unwrapped, "max_steps", cap) or cap))
        self.trees: dict[tuple, _Tree] = {}
        self.nodes = 0
        self.steps = 0  # environment steps taken (what the trees saved is the reference path's minus these)

    def play(self, actions: np.ndarray, entries: int, seed: int | None) -> Episodes:
        """Each row of ``actions`` (N, entries: the environment's action for each code) plays one
        episode from the start ``reset(seed=seed)`` reaches."""
        env = self.env
        observation, _ = env.reset(seed=seed)
        start = state_key(self.unwrapped)
        tree = self.trees.get(start)
        if tree is None:
            if self.nodes > MAX_NODES:
                self.trees.clear()
                self.nodes = 0
            tree = self.trees[start] = _Tree(int(self.perception(observation)), start, self._left(start))
            self.nodes += 1
        live = 0  # the node the environment is at
        count = len(actions)
        steps = np.zeros(count, dtype=np.int64)
        total = np.zeros(count, dtype=np.float64)
        last = np.zeros(count, dtype=np.float64)
        terminated = np.zeros(count, dtype=bool)
        truncated = np.zeros(count, dtype=bool)
        visited = np.zeros((count, entries), dtype=bool)
        left = np.zeros(count, dtype=np.float64)
        codes, rewards, ends, children, depth = tree.code, tree.reward, tree.end, tree.children, tree.depth
        for i in range(count):
            row = actions[i]
            node, reward = 0, 0.0
            while ends[node] == 0:
                code = codes[node]
                visited[i, code] = True
                action = int(row[code])
                child = children[node].get(action)
                if child is None:
                    if live != node:
                        env.reset(seed=seed)
                        for past in tree.path(node):
                            env.step(past)
                            self.steps += 1
                    child = live = self._grow(tree, node, action)
                    codes, rewards, ends, children, depth = tree.code, tree.reward, tree.end, tree.children, tree.depth
                reward += rewards[child]
                node = child
            steps[i] = self.cap if ends[node] == 3 else depth[node]
            total[i] = reward
            last[i] = 0.0 if ends[node] == 3 else rewards[node]
            terminated[i] = ends[node] == 1
            truncated[i] = ends[node] != 1
            left[i] = tree.remaining[tree.final.get(node, node)]
        info = {"last_reward": last}
        if self.remaining is not None:
            info["remaining"], info["start_remaining"] = left, np.full(count, tree.remaining[0])
        return Episodes(steps=steps, reward=total, terminated=terminated, truncated=truncated, info=info,
                        visited=visited)

    def _left(self, key: tuple) -> float:
        return self.remaining(self.unwrapped, key) if self.remaining is not None else 0.0

    def _grow(self, tree: _Tree, node: int, action: int) -> int:
        """Step the environment (at ``node``) with ``action``: the new child. ``end``: 1 terminated, 2 cut
        by MiniGrid's own limit or the cap, 3 a loop (cut at the cap, with no reward on the way)."""
        observation, reward, ended, cut, _ = self.env.step(action)
        self.steps += 1
        self.nodes += 1
        depth = tree.depth[node] + 1
        key = state_key(self.unwrapped)
        left = self._left(key)
        if ended:
            return tree.add(node, action, -1, float(reward), 1, None, left)
        if cut or depth >= self.cap:
            return tree.add(node, action, -1, float(reward), 2, None, left)
        again = tree.loops(node, key)
        if again >= 0:
            child = tree.add(node, action, -1, float(reward), 3, None, left)
            tree.final[child] = tree.at_cap(node, again, self.cap)
            return child
        return tree.add(node, action, int(self.perception(observation)), float(reward), 0, key, left)
