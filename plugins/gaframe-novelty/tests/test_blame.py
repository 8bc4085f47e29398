"""The blame engine: plus selection whose mutation is aimed at the entries the game's credit blames."""

import csv
import json

import numpy as np
import pytest

from gaframe import EngineSetup, GaframeError, Outcome, TableLayout
from gaframe.testing import check_engine, check_plugin, invoke
from gaframe_novelty.blame import BlameGA, picked, weights

nan = np.nan


def test_the_engine_keeps_the_contract():
    check_plugin("engine", "blame")
    check_engine(BlameGA)


def test_the_lowest_credit_is_most_to_blame_and_unread_entries_are_not():
    w = weights(np.array([[1.0, 0.0, 0.5, nan],   # in proportion between the lowest and the highest
                          [0.3, 0.3, nan, nan],   # all known equal: every known entry
                          [nan, nan, nan, nan],   # none known
                          [2.0, nan, nan, nan]]))  # one known
    np.testing.assert_array_equal(w, [[0.0, 1.0, 0.5, 0.0], [1.0, 1.0, 0.0, 0.0], [0.0] * 4, [1.0, 0, 0, 0]])


def test_every_child_gets_an_entry_and_never_one_its_credit_clears():
    rng = np.random.default_rng(0)
    w = np.tile([[0.0, 1.0, 0.5, 0.0]], (4000, 1))
    pick = picked(w, 0.3, rng)
    assert pick.any(axis=1).all()
    assert not pick[:, [0, 3]].any()  # the entry of the highest credit and the unread one: never
    none = 0.7 * 0.85  # neither picked by its own draw: then one, 2 : 1 by w
    assert abs(pick[:, 1].mean() - (0.3 + none * 2 / 3)) < 0.03 and abs(pick[:, 2].mean() - (0.15 + none / 3)) < 0.03
    none = picked(np.zeros((4000, 4)), 0.3, np.random.default_rng(1))  # nothing known: one entry, uniformly
    assert (none.sum(axis=1) == 1).all() and np.all(np.abs(none.mean(axis=0) - 0.25) < 0.03)


def _setup(population=10, seed=0, crossover_rate=0.0, layout=None):
    from gaframe_ga.operators import BitFlip, OnePoint
    from gaframe_selection.schemes import Tournament

    return EngineSetup(layout=layout or TableLayout(3, 2, 2), population=population, selection=Tournament(size=2),
                       crossover=OnePoint(), mutation=BitFlip(), crossover_rate=crossover_rate,
                       mutation_rate=0.05, elitism=1, rng=np.random.default_rng(seed))


def test_a_child_changes_only_where_its_episodes_went_wrong():
    # one table in every place; its episodes read entries 0-5, and those that failed read 2 and 5 only
    setup = _setup(population=50)
    one = setup.layout.random(1, np.random.default_rng(3))
    engine = BlameGA(setup)
    engine.population = np.repeat(one, 50, axis=0)
    credit = np.tile([[1.0, 1.0, 0.0, 1.0, 1.0, 0.0, nan, nan]], (50, 1))
    for _ in range(3):
        engine.observe(Outcome(credit=credit))
        engine.tell(np.zeros(50))
        changed = (engine.ask().reshape(50, 8, 4) != one.reshape(1, 8, 4)).any(axis=2)
        assert not changed[:, [0, 1, 3, 4, 6, 7]].any()
        assert changed[:, [2, 5]].any(axis=1).mean() > 0.5  # a picked entry may by chance flip no bit


def test_the_fittest_stay_and_the_options_are_checked():
    engine = BlameGA(_setup())
    first = engine.ask().copy()
    engine.observe(Outcome(credit=np.zeros((10, 8))))
    engine.tell(np.arange(10.0))
    np.testing.assert_array_equal(engine.members[0], first[9])
    engine.observe(Outcome(credit=np.zeros((10, 8))))
    engine.tell(np.full(10, -1.0))  # every child worse: the members stay as they were
    np.testing.assert_array_equal(engine.members[0], first[9])
    assert engine.member_fitness[0] == 9.0
    with pytest.raises(GaframeError, match="tell\\(\\) before observe\\(\\)"):
        engine.tell(np.zeros(10))
    with pytest.raises(GaframeError, match="blame engine: blamed must be a number in \\(0, 1\\], got 0"):
        BlameGA(_setup(), blamed=0)
    with pytest.raises(GaframeError, match="blame engine: rate must be a number in \\(0, 1\\], got 'x'"):
        BlameGA(_setup(), rate="x")


MAZE = ["--env", "maze", "-m", "5", "--fitness", "collected", "--engine", "blame"]


def test_the_maze_with_the_papers_fitness_is_solved_and_resumes_exactly(tmp_path):
    code, _, err = invoke("run", *MAZE, "--seed", "3", "--out", tmp_path / "solved")
    assert code == 0, err
    result = json.loads((tmp_path / "solved" / "result.json").read_text())
    assert result["solved"] and result["best_fitness"] == 1.0
    # the paper's GA with the same generations does not get there on this seed
    code, _, err = invoke("run", *MAZE[:-2], "--seed", "3", "--generations", str(result["generations"]),
                          "--out", tmp_path / "ga")
    assert code == 0, err
    assert not json.loads((tmp_path / "ga" / "result.json").read_text())["solved"]
    whole, cut, pool = tmp_path / "whole", tmp_path / "cut", tmp_path / "pool"
    args = [*MAZE, "--seed", "3", "--generations", "12"]  # not solved by then
    assert invoke("run", *args, "--out", whole).code == 0
    assert invoke("run", *args[:-1], "5", "--out", cut).code == 0
    assert invoke("resume", cut, "--generations", "12").code == 0
    rows = lambda d: [{k: v for k, v in r.items() if k != "seconds"}  # noqa: E731
                      for r in csv.DictReader(open(d / "history.csv"))]
    assert rows(cut) == rows(whole) and float(rows(whole)[-1]["best"]) < 1.0
    assert invoke("run", *args, "--evaluator", "processes", "--out", pool).code == 0
    assert rows(pool) == rows(whole)
