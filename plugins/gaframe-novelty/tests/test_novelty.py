"""The novelty engine: it sees each table's behaviour, keeps the contract, and learns where the GA drifts."""

import csv
import json

import numpy as np
import pytest

from gaframe import EngineSetup, GaframeError, Outcome, Problem, TableLayout
from gaframe.testing import check_engine, check_plugin, invoke
from gaframe_novelty.engine import NoveltyGA, novelty


def test_the_engine_keeps_the_contract():
    check_plugin("engine", "novelty")
    check_engine(NoveltyGA)
    check_engine(lambda setup: NoveltyGA(setup, archive=3, add=2))  # a full archive overwrites its oldest


def test_novelty_is_the_mean_distance_to_the_nearest_others():
    behaviour = np.array([[0.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, 1.0]])
    # squared distances per dimension: row 0 -> 0.5, 1.0, 1.0; row 2 -> 0 (its twin), 0.5, 1.0
    got = novelty(behaviour, np.zeros((0, 2)), neighbours=2)
    np.testing.assert_allclose(got, [0.75, 0.5, 0.25, 0.25])
    assert novelty(behaviour[:1], np.zeros((0, 2)), neighbours=5).tolist() == [0.0]  # no one to compare with
    archived = novelty(behaviour[:1], np.array([[0.0, 0.0]]), neighbours=1)
    assert archived.tolist() == [0.0]  # the archive counts as a neighbour


def _setup(population=10, seed=0, crossover_rate=0.9, mutation_rate=0.05, size=2):
    from gaframe_ga.operators import BitFlip, Uniform
    from gaframe_selection.schemes import Tournament

    return EngineSetup(layout=TableLayout(4, 2, 1), population=population, selection=Tournament(size=size),
                       crossover=Uniform(), mutation=BitFlip(), crossover_rate=crossover_rate,
                       mutation_rate=mutation_rate, elitism=1, rng=np.random.default_rng(seed))


@pytest.mark.parametrize("weight", [0.0, 1.0])
def test_on_a_plateau_the_new_behaviour_breeds(weight):
    # no crossover, no mutation: each child is a copy of the parent its tournament of 20 picked by score
    engine = NoveltyGA(_setup(population=40, crossover_rate=0.0, mutation_rate=0.0, size=20), weight=weight)
    population = engine.ask()
    behaviour = np.zeros((40, 3))
    behaviour[33] = 1.0  # one table does something no other does; all score the same
    engine.observe(Outcome(behaviour=behaviour))
    engine.tell(np.zeros(40))
    copies = int(np.sum(np.all(engine.ask()[1:] == population[33], axis=1)))
    assert engine.novelty[33] > 0.9 and np.all(engine.novelty[np.arange(40) != 33] < 0.1)
    if weight:  # table 33 wins every tournament it is drawn into: about 1 - (39/40)**20, 40% of 39 children
        assert copies >= 10
    else:  # the fitness alone: a tie, and ties go to the lower index: table 33 seldom wins one
        assert copies <= 2


def test_options_and_order_are_checked():
    with pytest.raises(GaframeError, match="weight must be a number >= 0"):
        NoveltyGA(_setup(), weight=-1)
    with pytest.raises(GaframeError, match="neighbours must be an integer >= 1"):
        NoveltyGA(_setup(), neighbours=0)
    engine = NoveltyGA(_setup())
    with pytest.raises(GaframeError, match="tell\\(\\) before observe\\(\\)"):
        engine.tell(np.zeros(10))
    with pytest.raises(GaframeError, match="a behaviour row per table"):
        engine.observe(Outcome(behaviour=np.zeros((3, 2))))


def test_the_kernel_gives_the_behaviour_usage_and_info_of_each_table():
    problem = Problem(env="gym", perception="gym-auto", codec="gym-actions", fitness="normalized-return",
                      series_length=1, options={"env": {"id": "FrozenLake-v1", "is_slippery": False}})
    task = problem.build()
    genomes = task.layout.random(12, np.random.default_rng(4))
    fitness, outcome = task.outcome(genomes, seed=3, wants=("behaviour", "usage", "info"))
    np.testing.assert_array_equal(fitness, task.evaluate(genomes, 3))
    episodes = task.episodes(task.layout.decode(genomes), 3, 0)
    visited = np.asarray(episodes.visited, dtype=float)
    np.testing.assert_array_equal(outcome.behaviour, visited)  # the default descriptor: the entries read
    np.testing.assert_array_equal(outcome.usage, visited)
    assert set(outcome.info) >= {"last_reward"} and outcome.info["last_reward"].shape == (12,)
    nothing = task.outcome(genomes, seed=3, wants=())[1]
    assert nothing.behaviour is None and nothing.usage is None and not nothing.info


RUN = ["--env", "gym", "--set", "id=CliffWalking-v1", "--seed", "1"]
#: novelty as docs/sparse.md measured it: about two flipped bits a table (the cliff's table has 128)
NOVELTY = ["--engine", "novelty", "--mutation-rate", "0.015625"]


def test_it_learns_the_cliff_walk_where_the_ga_sees_nothing(tmp_path):
    # novelty at about 2 bits a table, the bridge's default on the toy-text grids before the credit engine
    code, _, err = invoke("run", *RUN, *NOVELTY, "--out", tmp_path / "nov")
    assert code == 0, err
    result = json.loads((tmp_path / "nov" / "result.json").read_text())
    assert result["solved"] and result["solved_on"] == "exact" and result["best_fitness"] == 1.0
    config = (tmp_path / "nov" / "config.toml").read_text()
    assert 'engine = "novelty"' in config and "mutation_rate = 0.015625" in config
    # the paper's GA with the same budget of generations sees fitness 0 in every one of them
    code, _, err = invoke("run", *RUN, "--engine", "generational", "--generations", str(result["generations"]),
                          "--out", tmp_path / "ga")
    assert code == 0, err
    ga = json.loads((tmp_path / "ga" / "result.json").read_text())
    assert not ga["solved"] and ga["best_fitness"] == 0.0
    ga_config = (tmp_path / "ga" / "config.toml").read_text()
    assert "mutation_rate = 0.05" in ga_config and 'mutation = "gaframe-ga:bitflip"' in ga_config  # the paper's


def test_a_resumed_run_continues_exactly_and_workers_change_nothing(tmp_path):
    whole, cut = tmp_path / "whole", tmp_path / "cut"
    args = [*RUN, *NOVELTY, "--set", "engine.archive=20"]
    assert invoke("run", *args, "--generations", "30", "--out", whole).code == 0
    assert invoke("run", *args, "--generations", "12", "--out", cut).code == 0
    assert invoke("resume", cut, "--generations", "30").code == 0
    rows = lambda d: [{k: v for k, v in r.items() if k != "seconds"}  # noqa: E731
                      for r in csv.DictReader(open(d / "history.csv"))]
    assert rows(cut) == rows(whole)
    pool = tmp_path / "pool"
    assert invoke("run", *args, "--generations", "30", "--evaluator", "processes", "--out", pool).code == 0
    assert rows(pool) == rows(whole)


# -- MAP-Elites ------------------------------------------------------------------------------------------
def test_map_elites_keeps_the_contract():
    from gaframe_novelty.mapelites import MapElites

    check_plugin("engine", "map-elites")
    check_engine(MapElites)
    check_engine(lambda setup: MapElites(setup, bins=3))


def test_each_cell_keeps_its_fittest_table():
    from gaframe_novelty.mapelites import MapElites

    engine = MapElites(_setup(population=6), bins=2)
    tables = engine.ask().copy()
    behaviour = np.array([[0.1, 0.1], [0.2, 0.3], [0.9, 0.1], [0.9, 0.9], [0.6, 0.7], [0.1, 0.2]])
    engine.observe(Outcome(behaviour=behaviour))
    engine.tell(np.array([0.2, 0.5, 0.1, 0.0, 0.3, 0.5]))
    # cells (row-major, 2 bins): 0 <- tables 0, 1, 5 (fittest 1 and 5 tie at 0.5: the first), 2 <- 2, 3 <- 3, 4
    assert engine.cells.tolist() == [0, 2, 3]
    np.testing.assert_array_equal(engine.elites, tables[[1, 2, 4]])
    assert engine.elite_fitness.tolist() == [0.5, 0.1, 0.3]
    children = engine.ask()
    engine.observe(Outcome(behaviour=np.array([[0.1, 0.1]] * 6)))
    engine.tell(np.array([0.9, 0.1, 0.1, 0.1, 0.1, 0.1]))  # a fitter child takes cell 0; the others are not fitter
    assert engine.cells.tolist() == [0, 2, 3] and engine.elite_fitness.tolist() == [0.9, 0.1, 0.3]
    np.testing.assert_array_equal(engine.elites[0], children[0])


def test_a_map_elites_run_draws_its_archive_and_resumes_exactly(tmp_path):
    args = ["--env", "maze", "--engine", "map-elites", "--seed", "4", "--population", "10", "--target", "1"]
    assert invoke("run", *args, "--generations", "30", "--out", tmp_path / "whole").code == 0
    assert invoke("run", *args, "--generations", "12", "--out", tmp_path / "cut").code == 0
    assert invoke("resume", tmp_path / "cut", "--generations", "30").code == 0
    rows = lambda d: [{k: v for k, v in r.items() if k != "seconds"}  # noqa: E731
                      for r in csv.DictReader(open(d / "history.csv"))]
    assert rows(tmp_path / "cut") == rows(tmp_path / "whole")
    for run in ("whole", "cut"):
        picture = tmp_path / run / "archive.png"
        assert picture.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    meta = np.load(tmp_path / "whole" / "checkpoint.npz")
    assert len(meta["engine.cells"]) > 10  # a map of different solutions, not one


def test_map_elites_refuses_a_descriptor_a_grid_cannot_hold(tmp_path):
    code, _, err = invoke("run", "--env", "gym", "--set", "id=CliffWalking-v1", "--engine", "map-elites",
                          "--generations", "2", "--out", tmp_path / "x")
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "the behaviour has 64 numbers a table" in err and "use --engine novelty" in err


def test_the_engines_curves_are_history_columns_and_gaframe_plot_draws_them(tmp_path):
    out = tmp_path / "nov"
    assert invoke("run", *RUN, *NOVELTY, "--generations", "6", "--out", out).code == 0
    rows = list(csv.DictReader(open(out / "history.csv")))
    assert list(rows[0])[-2:] == ["engine.novelty", "seconds"] and len(rows) == 6
    assert all(float(r["engine.novelty"]) > 0 for r in rows)
    engine = NoveltyGA(_setup())
    engine.observe(Outcome(behaviour=np.eye(10)))
    engine.tell(np.zeros(10))
    assert engine.curves() == {"novelty": pytest.approx(float(engine.novelty.mean()))}
    code, printed, err = invoke("plot", out, "--out", tmp_path / "curves.png")
    assert code == 0, err
    assert (tmp_path / "curves.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    ga = tmp_path / "ga"  # an engine without curves: no such column
    assert invoke("run", *RUN, "--engine", "generational", "--generations", "2", "--out", ga).code == 0
    assert not any(k.startswith("engine.") for k in next(csv.DictReader(open(ga / "history.csv"))))


def test_curves_that_are_not_numbers_fail_the_kit():
    class Bad(NoveltyGA):
        def curves(self):
            return {"novelty": "high"}

    with pytest.raises(AssertionError, match="curves\\(\\) must return a dict of names to numbers"):
        check_engine(Bad)
