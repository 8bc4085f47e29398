"""Plus selection, (N + N): the GA's breeding, the N fittest of members and children stay, ties to the newer table;
the kit's engine checks; state as plain data; the mates option. Through the kernel (same seed same run whatever the
evaluator and the sweep's jobs, a resume after a kill is the uncut run, bad options in one line) it is one of the
engines of test_niching.py."""

import numpy as np
import pytest

from gaframe import EngineSetup, GaframeError, TableLayout
from gaframe.testing import check_engine
from gaframe_ga.operators import BitFlip, OnePoint
from gaframe_ga.plus import PlusSelection
from gaframe_selection.schemes import Tournament

LAYOUT = TableLayout(6, 2, 1)


def plus(seed=0, population=40, crossover_rate=0.9, mutation_rate=0.05, **options):
    return PlusSelection(EngineSetup(
        layout=LAYOUT, population=population, selection=Tournament(3), crossover=OnePoint(), mutation=BitFlip(),
        crossover_rate=crossover_rate, mutation_rate=mutation_rate, elitism=1, rng=np.random.default_rng(seed),
    ), **options)


def onemax(pop):
    return pop.mean(axis=1)


def rows(tables):
    return {t.tobytes() for t in tables}


def test_the_kit_passes():
    check_engine(PlusSelection)
    check_engine(lambda setup: PlusSelection(setup, ties="parent"), population=7)


def test_the_members_are_the_fittest_of_members_and_children():
    e = plus(seed=1)
    e.tell(onemax(e.ask()))
    for _ in range(5):
        members, member_fitness = e.members.copy(), e.member_fitness.copy()
        children = e.ask().copy()
        f = onemax(children)
        e.tell(f)
        pool = np.concatenate([member_fitness, f])
        assert np.array_equal(e.member_fitness, np.sort(pool)[::-1][:40])  # the 40 best values, in rank order
        assert rows(e.members) <= rows(members) | rows(children)
        assert np.array_equal(e.member_fitness, onemax(e.members))


@pytest.mark.parametrize("ties", ["child", "parent"])
def test_ties_go_to_the_newer_table_only_when_asked(ties):
    e = plus(ties=ties)
    first = e.ask().copy()
    e.tell(np.ones(40))
    children = e.ask().copy()
    e.tell(np.ones(40))  # every child exactly as fit as every member
    assert np.array_equal(e.members, children if ties == "child" else first)
    # half the next children as fit: with ties to the child they come first and push out the oldest members
    kept, newer = e.members.copy(), e.ask().copy()
    fitness = np.where(np.arange(40) % 2 == 0, 1.0, 0.0)
    e.tell(fitness)
    if ties == "child":
        assert np.array_equal(e.members, np.concatenate([newer[::2], kept[:20]]))
    else:
        assert np.array_equal(e.members, kept)
    assert np.all(e.member_fitness == 1.0)


def test_a_worse_child_never_enters_and_the_best_never_falls():
    e = plus(seed=4)
    best = []
    for generation in range(60):
        f = onemax(e.ask())
        if generation == 30:
            kept = e.members.copy()
            e.tell(np.full(40, -1.0))  # every child worse than every member
            assert np.array_equal(e.members, kept)
            continue
        e.tell(f)
        best.append(e.member_fitness.max())
    assert all(b >= a for a, b in zip(best, best[1:])) and best[-1] > 0.85 and best[0] < 0.8


def test_the_state_is_plain_data_and_round_trips_from_any_generation(round_trips):
    e = round_trips(lambda seed: plus(seed=seed), ("members", "member_fitness"))
    state = e.state()
    state["member_fitness"] = state["member_fitness"][:5]
    with pytest.raises(GaframeError, match="plus-selection engine: checkpoint members"):
        plus().restore(state)


# -- mating far apart (the mates option of plus-selection and restricted-tournament) ---------------


class Picks:
    """A selection that returns fixed indices (and records how many it was asked for)."""

    def __init__(self, picks):
        self.picks, self.asked = np.asarray(picks), []

    def __call__(self, fitness, count, rng):
        self.asked.append(count)
        return self.picks[:count]


def test_with_mates_each_parent_mates_the_farthest_of_its_candidates():
    from gaframe_ga.replacement import RestrictedTournament

    layout = TableLayout(3, 2, 1)  # 8 bits
    members = np.zeros((4, 8), np.uint8)
    members[1, :2] = members[2, :6] = members[3, :4] = 1  # 2, 6 and 4 bits from member 0
    # pairs = 2: first parents 0 and 0, candidates (1, 2, 3) and (3, 1, 1): the farthest are 2 and 3
    selection = Picks([0, 0, 1, 2, 3, 3, 1, 1])
    for cls, options in ((PlusSelection, {}), (RestrictedTournament, {"window": 4})):
        e = cls(EngineSetup(layout=layout, population=4, selection=selection, crossover=OnePoint(), mutation=BitFlip(),
                            crossover_rate=1.0, mutation_rate=0.0, elitism=0, rng=np.random.default_rng(0)),
                mates=3, **options)
        children = e._bred(members, np.zeros(4), 3)
        assert selection.asked[-1] == 8
        # every child is a crossover of member 0 with its mate: its bits beyond the mate's ones stay 0
        for child, mate in zip(children, (2, 3, 2, 3)):  # the children of pair i are rows i and 2 + i
            assert np.all(child <= members[mate])
        assert np.array_equal(children[0] | children[2], members[2])
        assert np.array_equal(children[1] | children[3], members[3])


def test_mates_one_is_the_breeding_draw_for_draw_and_the_kit_passes_with_mates():
    a, b = plus(seed=7), plus(seed=7, mates=1)
    for _ in range(5):
        f = onemax(a.ask())
        assert np.array_equal(a.ask(), b.ask())
        a.tell(f)
        b.tell(f)
    check_engine(lambda setup: PlusSelection(setup, mates=3))
    from gaframe_ga.replacement import RestrictedTournament

    check_engine(lambda setup: RestrictedTournament(setup, window=5, mates=4))
