"""The credit engine: policy switching on each entry's credit; Taxi, the task no other engine learnt."""

import csv
import json

import numpy as np
import pytest

from gaframe import EngineSetup, GaframeError, Outcome, Problem, TableLayout
from gaframe.testing import check_engine, check_plugin, invoke
from gaframe_novelty.credit import CreditGA, switched


def test_the_engine_keeps_the_contract():
    check_plugin("engine", "credit")
    check_engine(CreditGA)


def test_each_entry_comes_from_the_parent_with_the_higher_credit():
    rng = np.random.default_rng(0)
    first = np.zeros((2000, 3 * 2), dtype=np.uint8)  # 3 entries of 2 bits
    second = np.ones_like(first)
    nan = np.nan
    first_credit = np.tile([[5.0, 1.0, nan]], (2000, 1))
    second_credit = np.tile([[4.0, 2.0, 3.0]], (2000, 1))
    child = switched(first, second, first_credit, second_credit, 2, rng)
    assert np.all(child[:, 0:2] == 0)  # entry 0: the first parent's credit is higher
    assert np.all(child[:, 2:4] == 1)  # entry 1: the second's
    assert np.all(child[:, 4] == child[:, 5])  # entry 2, not known for one: a coin for the whole entry ...
    assert 0.45 < child[:, 4].mean() < 0.55  # ... a fair one
    equal = switched(first, second, np.ones((2000, 3)), np.ones((2000, 3)), 2, np.random.default_rng(1))
    assert 0.45 < equal.mean() < 0.55


def _setup(population=10, seed=0, crossover_rate=1.0, mutation_rate=0.0):
    from gaframe_ga.operators import BitFlip
    from gaframe_selection.schemes import Tournament

    return EngineSetup(layout=TableLayout(3, 2, 1), population=population, selection=Tournament(size=2),
                       crossover=None, mutation=BitFlip(), crossover_rate=crossover_rate,
                       mutation_rate=mutation_rate, elitism=1, rng=np.random.default_rng(seed))


def test_children_combine_what_each_table_does_best():
    # ten tables, each best at its own entry (of 8): without mutation, the children gather the best entries
    engine = CreditGA(_setup())
    population = engine.ask()
    credit = np.zeros((10, 8))
    for i in range(8):
        credit[i, i] = 1.0
    engine.observe(Outcome(credit=credit))
    engine.tell(np.zeros(10))
    children = engine.ask()[1:].reshape(9, 8, 2)
    shaped = population.reshape(10, 8, 2)
    # wherever a child took entry e from table e (the one best there), that was its higher-credit parent
    takes_best = [np.mean([np.array_equal(c[e], shaped[e, e]) for c in children]) for e in range(8)]
    assert min(takes_best) >= 0.0 and np.mean(takes_best) > 0.15  # chance alone would give about 1/10 or less


def test_order_and_shape_are_checked():
    engine = CreditGA(_setup())
    with pytest.raises(GaframeError, match="tell\\(\\) before observe\\(\\)"):
        engine.tell(np.zeros(10))
    with pytest.raises(GaframeError, match="a credit row per table, one value per entry \\(10, 8\\)"):
        engine.observe(Outcome(credit=np.zeros((10, 3))))
    with pytest.raises(GaframeError, match="population must be >= 2"):
        CreditGA(_setup(population=1))


def test_the_kernel_gives_exact_values_on_a_known_transition_table_and_fitness_elsewhere():
    from gaframe_gymnasium.mdp import KnownMDP

    options = {"env": {"id": "FrozenLake-v1", "is_slippery": False}}
    task = Problem(env="gym", perception="gym-auto", codec="gym-actions", fitness="normalized-return",
                   series_length=1, options=options).build()
    genomes = task.layout.random(12, np.random.default_rng(4))
    fitness, outcome = task.outcome(genomes, seed=3, wants=("credit",))
    np.testing.assert_array_equal(fitness, task.evaluate(genomes, 3))
    env = task.env
    policies = task.codec.lookup[task.layout.decode(genomes)[:, :16, 0]]
    np.testing.assert_allclose(outcome.credit[:, :16], KnownMDP(env.unwrapped, env.cap).values(policies))
    assert outcome.credit.shape == (12, 16)
    # sampled (exact=off): the kernel's credit, the fitness where the episode read the entry, NaN elsewhere
    sampled = Problem(env="gym", perception="gym-auto", codec="gym-actions", fitness="normalized-return",
                      series_length=1, options={"env": {**options["env"], "exact": "off"}}).build()
    fitness, outcome = sampled.outcome(genomes, seed=3, wants=("credit",))
    visited = sampled.episodes(sampled.layout.decode(genomes), 3, 0).visited
    expected = np.where(visited, fitness[:, None], np.nan)
    np.testing.assert_array_equal(outcome.credit, expected)
    assert task.outcome(genomes, seed=3, wants=())[1].credit is None


TAXI = ["--env", "gym", "--set", "id=Taxi-v4", "--seed", "1"]


def test_taxi_is_learnt_with_the_bridges_defaults_where_the_papers_ga_is_not(tmp_path):
    code, _, err = invoke("run", *TAXI, "--out", tmp_path / "credit")
    assert code == 0, err
    result = json.loads((tmp_path / "credit" / "result.json").read_text())
    assert result["solved"] and result["solved_on"] == "exact" and result["best_fitness"] == 1.0
    config = (tmp_path / "credit" / "config.toml").read_text()
    assert 'engine = "gaframe-novelty:credit"' in config and 'mutation = "gaframe-ga:entry"' in config
    assert "mutation_rate = 0.02" in config
    # the paper's GA with the same budget of generations is far from it: a fitness of 0.9 is a mean return of
    # about -194 (normalized between Taxi's worst, -10 a step for 200 steps, and the target 7.0)
    code, _, err = invoke("run", *TAXI, "--engine", "generational", "--generations", str(result["generations"]),
                          "--out", tmp_path / "ga")
    assert code == 0, err
    ga = json.loads((tmp_path / "ga" / "result.json").read_text())
    assert not ga["solved"] and ga["best_fitness"] < 0.9


def test_the_users_settings_win_over_the_suggestion(tmp_path):
    code, _, err = invoke("run", *TAXI, "--mutation", "bitflip", "--mutation-rate", "0.003", "--generations", "3",
                          "--out", tmp_path / "own")
    assert code == 0, err
    config = (tmp_path / "own" / "config.toml").read_text()
    assert 'engine = "gaframe-novelty:credit"' in config and 'mutation = "bitflip"' in config
    assert "mutation_rate = 0.003" in config and "generations = 3" in config


def test_a_resumed_run_continues_exactly_and_workers_change_nothing(tmp_path):
    whole, cut = tmp_path / "whole", tmp_path / "cut"
    args = TAXI  # not solved within 20 generations
    assert invoke("run", *args, "--generations", "20", "--out", whole).code == 0
    assert invoke("run", *args, "--generations", "8", "--out", cut).code == 0
    assert invoke("resume", cut, "--generations", "20").code == 0
    rows = lambda d: [{k: v for k, v in r.items() if k != "seconds"}  # noqa: E731
                      for r in csv.DictReader(open(d / "history.csv"))]
    assert rows(cut) == rows(whole)
    pool = tmp_path / "pool"
    assert invoke("run", *args, "--generations", "20", "--evaluator", "processes", "--out", pool).code == 0
    assert rows(pool) == rows(whole)
