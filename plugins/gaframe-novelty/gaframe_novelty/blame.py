"""Blame-aimed mutation: a child is mutated at the entries its episodes blame, not anywhere in its table.

A table's fitness says how well the whole table did, but the episodes that failed read only some of its
entries: where the game gives each entry's credit (``Outcome.credit``: how well the table did from the
moments it read the entry), the entries with the lowest credit are the ones to change, and the entries
that only successful moments read are better left alone. The maze's credit of an entry is the share of
the items whose leg read it that were collected: a table that collects three of four items is changed
where it went wrong on the fourth, instead of being broken where it was right on the first three.

One generation, on (N, L) arrays, the plus selection's (``gaframe_ga.plus``), with ties to the child:

1. the N fittest of the members and the children stay, each with the credit its episodes gave;
2. the run's selection picks 2 * ceil(N / 2) parents from the members, each pair crossed over by the
   run's crossover with probability ``crossover_rate``; an entry of a child carries the credit of the
   parent most of its bits came from;
3. each entry of a child is picked with probability ``blamed * w``: ``w`` is 1 at the entries with the
   lowest credit in the child, 0 at the highest and 0 where the credit is not known (entries no episode
   read), in proportion between; when all known credits are equal, ``w`` is 1 at every known entry. A child
   with no entry picked gets one, drawn by ``w`` (uniformly over all entries when none is known);
4. the run's mutation, at ``rate``, is applied to the picked entries only.

The run's ``elitism`` is not used either: a member leaves only for a table at least as fit, so the
members' best never falls. The run's ``mutation_rate`` is not used: the mutation is aimed, and its rate inside a picked entry is
``rate``. Where a game gives no credit of its own, the kernel's (the episode's fitness at every entry it
read) is the same at every entry a table read, and the engine mutates those, never the unread ones.

The state is the children (``population``), the members with their fitness and credit, the generation
and the generator: ``state()`` and ``restore()`` round-trip it exactly.
"""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from gaframe import EngineSetup, GaframeError
from gaframe_ga.engine import PopulationEngine
from gaframe_novelty.credit import TakesCredit
from gaframe_novelty.engine import check_sizes


def weights(credit: np.ndarray) -> np.ndarray:
    """(C, entries) credit (NaN: not known) -> how much each entry is to blame, in [0, 1]: 1 at a row's
    lowest known credit, 0 at its highest and in proportion between; 1 at every known entry of a row whose
    known credits are all equal; 0 where the credit is not known."""
    known = ~np.isnan(credit)
    high = np.max(np.where(known, credit, -np.inf), axis=1, keepdims=True)
    low = np.min(np.where(known, credit, np.inf), axis=1, keepdims=True)
    span = high - low
    varied = span > 0  # False for a row with one known value, or none (then -inf - inf: not > 0)
    with np.errstate(invalid="ignore"):
        w = np.where(varied, (high - credit) / np.where(varied, span, 1.0), 1.0)
    return np.where(known, w, 0.0)


def picked(w: np.ndarray, blamed: float, rng: np.random.Generator) -> np.ndarray:
    """(C, entries) bool: each entry picked with probability ``blamed * w``; a row with none picked gets one,
    drawn in proportion to ``w`` (uniformly where its ``w`` is all 0). A draw for every entry and one for every
    row, so the random stream does not depend on the credit."""
    pick = rng.random(w.shape) < blamed * w
    spare = rng.random(w.shape[0])
    none = ~pick.any(axis=1)
    if none.any():
        rows = w[none]
        total = rows.sum(axis=1, keepdims=True)
        rows = np.where(total > 0, rows / np.where(total > 0, total, 1.0), 1.0 / w.shape[1])
        entry = np.count_nonzero(spare[none, None] >= np.cumsum(rows, axis=1)[:, :-1], axis=1)
        pick[np.flatnonzero(none), entry] = True
    return pick


class BlameGA(TakesCredit, PopulationEngine):
    """Built from one ``gaframe.EngineSetup``; options ``blamed`` (0.3: the probability that an entry of the
    lowest credit is mutated) and ``rate`` (0.25: the run's mutation's rate inside a mutated entry). See the
    module."""

    label = "blame engine: "
    kept = ("members", "member_fitness")
    fresh_arrays = True  # ask() and state() hand out arrays never changed afterwards

    def __init__(self, setup: EngineSetup, blamed: float = 0.3, rate: float = 0.25) -> None:
        check_sizes(setup, self.label)
        for name, value in (("blamed", blamed), ("rate", rate)):
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0 < value <= 1:
                raise GaframeError(f"{self.label}{name} must be a number in (0, 1], got {value!r}")
        self.blamed, self.rate = float(blamed), float(rate)
        self._operators(setup)
        self.members: np.ndarray | None
        self.member_fitness: np.ndarray | None
        self.member_credit: np.ndarray | None = None
        self._start(setup)

    def tell(self, fitness: np.ndarray) -> None:
        """The N fittest of members and children stay, ties to the child; then breed and mutate where blamed."""
        fitness = self._fitness(fitness)
        credit = self._credit_told()
        if self.members is None or self.member_fitness is None or self.member_credit is None:
            tables, values, credits = self.population, fitness, credit
        else:
            tables = np.concatenate([self.population, self.members])
            values = np.concatenate([fitness, self.member_fitness])
            credits = np.concatenate([credit, self.member_credit])
        keep = np.argsort(-values, kind="stable")[:self.size]
        self.members, self.member_fitness, self.member_credit = tables[keep], values[keep], credits[keep]
        self.population = self._children()
        self.generation += 1

    def _children(self) -> np.ndarray:
        """N children of the members: selected, crossed over, mutated at the entries their credit blames."""
        assert self.members is not None and self.member_fitness is not None and self.member_credit is not None
        rng, n, entries, width = self.rng, self.size, self.layout.entries, self.layout.entry_bits
        pairs = (n + 1) // 2
        parents = np.asarray(self.selection(self.member_fitness, 2 * pairs, rng))
        first, second = parents[:pairs], parents[pairs:]
        a, b = self.members[first], self.members[second]
        cross = rng.random(pairs) < self.crossover_rate
        swap = np.asarray(self.crossover(a, b, rng), dtype=bool)
        swap[~cross] = False
        children = np.concatenate([np.where(swap, b, a), np.where(swap, a, b)])[:n]
        from_second = swap.reshape(pairs, entries, width).sum(axis=2) * 2 > width  # most of an entry's bits
        ca, cb = self.member_credit[first], self.member_credit[second]
        credit = np.concatenate([np.where(from_second, cb, ca), np.where(from_second, ca, cb)])[:n]
        pick = picked(weights(credit), self.blamed, rng)
        mutated = np.asarray(self.mutation(children, self.rate, rng, self.layout), dtype=np.uint8)
        return np.where(np.repeat(pick, width, axis=1), mutated, children).astype(np.uint8, copy=False)

    def state(self) -> dict[str, Any]:
        state = super().state()
        state["member_credit"] = self.member_credit
        return state

    def restore(self, state: Mapping[str, Any]) -> None:
        super().restore(state)
        credit = state.get("member_credit")
        if self.members is None or credit is None:
            self.member_credit = None
            self.members = self.member_fitness = None
            return
        credit = np.asarray(credit, dtype=np.float64)
        if credit.shape != (self.size, self.layout.entries):
            raise GaframeError(f"{self.label}checkpoint member_credit has shape {credit.shape}, expected "
                               f"({self.size}, {self.layout.entries})")
        self.member_credit = credit.copy()
