"""The prototype the blame engine's options were chosen with: the maze, m = 5, the paper's fitness, outside the kernel.

A plain numpy loop, not gaframe's run: its own lockstep rollout of the default map (the batch path's
rules, with each entry's legs counted as ``MazeEnv.credit`` counts them), its own generator per seed, and
the engine of ``gaframe_novelty.blame`` written out (plus selection with ties to the child, tournament
parents, a one-point cut at action boundaries, mutation aimed at the entries of the lowest credit).
Rounds as the kernel plays them: up to 3 of 100 generations of 100 tables; a later round starts from the
best table so far, half the population its mutants (bit flips at 0.05), the rest random. Its seeds are
not the kernel's: seed 200 here draws other numbers than ``gaframe run --seed 200``. The kernel's own
numbers are the sweeps in docs/maze.md.

    .venv/bin/python benchmarks/blame_prototype.py 200 400 reads=1          # blamed=0.3, rate=0.25, cx=0.9, size=3
    .venv/bin/python benchmarks/blame_prototype.py 200 400 reads=1 cx=0.0   # without crossover
    .venv/bin/python benchmarks/blame_prototype.py 200 400 reads=1 size=2   # tournaments of 2
    .venv/bin/python benchmarks/blame_prototype.py 200 400 reads=1 prop=0   # blamed alike, not by credit
    .venv/bin/python benchmarks/blame_prototype.py 200 400                  # legs counted, as MazeEnv.credit does

The options were chosen with ``reads=1`` (each entry's credit counted over its reads, the first version),
seeds 200-399, 2026-12-25 12:17-12:25: the defaults 199/200 solved (median 23 generations), cx=0.0
191/200 (24), size=2 200/200 (24.5), every entry a failing leg read blamed alike (prop=0) 195/200 (27).
Counting legs, as the maze's credit does: the defaults 194/200 (24), cx=0.0 192/200 (24) (12:58-13:00;
reads=1 again 13:00-13:03: the same 199 and 191).
"""

from __future__ import annotations

import sys
import time

import numpy as np

from gaframe_maze.env import MazeEnv
from gaframe_maze.maze_map import MOVES

ENV = MazeEnv()
ENTRIES, M = 16, 5


def rollout(tables: np.ndarray, reads: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """(n, 16, 5) move codes -> the share of the items collected (n,) and each entry's credit (n, 16): the share
    of the legs reading it that were collected (``MazeEnv.credit``), or with ``reads`` the share of its reads
    that were on legs collected; NaN where never read."""
    mp, cap = ENV.map, ENV.cap
    n, count = tables.shape[0], len(mp.items)
    r, c = np.full(n, mp.start[0]), np.full(n, mp.start[1])
    k, ptr, code, t_item, collected = (np.zeros(n, np.int64) for _ in range(5))
    leg = np.zeros((n, ENTRIES), np.int64 if reads else bool)
    legs, good = np.zeros((n, ENTRIES)), np.zeros((n, ENTRIES))
    road, enc = np.pad(mp.road, 1), np.array([0, 1, 2])
    active = np.arange(n)
    while active.size:
        i = active
        decide = i[ptr[i] == 0]
        code[decide] = (enc[np.sign(mp.items[k[decide], 1] - c[decide])] * 4
                        + enc[np.sign(mp.items[k[decide], 0] - r[decide])])
        if reads:
            leg[decide, code[decide]] += 1
        else:
            leg[decide, code[decide]] = True
        move = MOVES[tables[i, code[i], ptr[i]]]
        nr, nc = r[i] + move[:, 0], c[i] + move[:, 1]
        ok = road[nr + 1, nc + 1]
        r[i], c[i] = np.where(ok, nr, r[i]), np.where(ok, nc, c[i])
        t_item[i] += 1
        ptr[i] = (ptr[i] + 1) % M
        hit = (r[i] == mp.items[k[i], 0]) & (c[i] == mp.items[k[i], 1])
        switched = i[hit | (~hit & (t_item[i] >= cap))]
        collected[i[hit]] += 1
        legs[switched] += leg[switched]
        good[i[hit]] += leg[i[hit]]
        leg[switched] = 0
        k[switched] += 1
        t_item[switched] = 0
        ptr[switched] = 0
        while switched.size:  # standing on the next item already
            live = switched[k[switched] < count]
            on = live[(r[live] == mp.items[k[live], 0]) & (c[live] == mp.items[k[live], 1])]
            collected[on] += 1
            k[on] += 1
            switched = on
        active = i[k[i] < count]
    with np.errstate(invalid="ignore"):
        return collected / count, np.where(legs > 0, good / legs, np.nan)


def bitflip(tables: np.ndarray, rate: float, rng: np.random.Generator) -> np.ndarray:
    """Each of a move's 2 bits flipped with probability ``rate``."""
    return tables ^ ((rng.random(tables.shape) < rate) + 2 * (rng.random(tables.shape) < rate))


def tournament(fitness: np.ndarray, count: int, rng: np.random.Generator, size: int) -> np.ndarray:
    entrants = rng.integers(0, len(fitness), size=(count, size))
    return entrants[np.arange(count), np.argmax(fitness[entrants], axis=1)]


def breed(members, fitness, credit, rng, blamed=0.3, rate=0.25, cx=0.9, size=3, prop=1):
    """The next children: tournament parents, a one-point cut (at a move) with probability ``cx``, each entry
    mutated with probability ``blamed * w`` (w: 1 at the lowest credit, 0 at the highest; all known entries
    alike when equal; at least one entry), bit flips at ``rate`` inside it. ``prop=0``: every entry a failing
    leg read blamed alike (w = 1 where credit < 1)."""
    pop = len(members)
    first = tournament(fitness, pop, rng, size)
    child, cred = members[first].copy(), credit[first]
    if cx > 0:
        mate = members[tournament(fitness, pop, rng, size)].reshape(pop, -1)
        flat = child.reshape(pop, -1)
        cut = rng.integers(1, flat.shape[1] * 2, size=pop) // 2
        crossed = np.where(np.arange(flat.shape[1])[None, :] >= cut[:, None], mate, flat).reshape(child.shape)
        do = rng.random(pop) < cx
        child[do] = crossed[do]
    known = ~np.isnan(cred)
    if prop:
        high = np.max(np.where(known, cred, -np.inf), axis=1, keepdims=True)
        low = np.min(np.where(known, cred, np.inf), axis=1, keepdims=True)
        span = high - low
        with np.errstate(invalid="ignore"):
            w = np.where(span > 0, (high - cred) / np.where(span > 0, span, 1), 1.0)
    else:
        w = (cred < 1).astype(float)
    w = np.where(known, w, 0.0)
    pick = rng.random((pop, ENTRIES)) < blamed * w
    none = ~pick.any(axis=1)
    if none.any():
        share = w[none] + 1e-12 * known[none]
        share /= share.sum(axis=1, keepdims=True)
        entry = (rng.random((none.sum(), 1)) > share.cumsum(axis=1)).sum(axis=1)
        pick[np.flatnonzero(none), np.minimum(entry, ENTRIES - 1)] = True
    return np.where(pick[:, :, None], bitflip(child, rate, rng), child)


def run(seed: int, generations: int = 100, rounds: int = 3, pop: int = 100, reads: int = 0, **options) -> int | None:
    """The generation (counted over the rounds) a table first collects every item, or None."""
    rng = np.random.default_rng(seed)
    best, best_fitness = None, -1.0
    for round in range(rounds):
        children = rng.integers(0, 4, size=(pop, ENTRIES, M))
        if round:
            children[0] = best
            children[1:pop // 2] = bitflip(np.repeat(best[None], pop // 2 - 1, 0), 0.05, rng)
        members = None
        for g in range(generations):
            fitness, credit = rollout(children, bool(reads))
            j = int(np.argmax(fitness))
            if fitness[j] > best_fitness:
                best, best_fitness = children[j].copy(), fitness[j]
            if best_fitness >= 1.0:
                return round * generations + g + 1
            if members is not None:  # plus selection, ties to the child (the children first, a stable sort)
                children = np.concatenate([children, members[0]])
                fitness = np.concatenate([fitness, members[1]])
                credit = np.concatenate([credit, members[2]])
            keep = np.argsort(-fitness, kind="stable")[:pop]
            members = children[keep], fitness[keep], credit[keep]
            children = breed(*members, rng, **options)
    return None


def main(argv: list[str]) -> None:
    first, stop, *settings = argv
    options = {key: float(value) if "." in value else int(value)
               for key, value in (setting.split("=") for setting in settings)}
    began = time.perf_counter()
    found = [run(seed, **options) for seed in range(int(first), int(stop))]
    solved = [g for g in found if g is not None]
    print(f"{options or 'defaults'}: {len(solved)}/{len(found)} solved within 3 rounds, median generations "
          f"{np.median(solved) if solved else '-'}, {time.perf_counter() - began:.1f} s")


if __name__ == "__main__":
    main(sys.argv[1:])
