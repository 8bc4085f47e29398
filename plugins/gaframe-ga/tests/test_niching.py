"""The niching engines: deterministic crowding (each child against its nearer parent) and restricted tournament
replacement (each child against the nearest of a window of members), ties to the child; state as plain data; through
the kernel: same seed same run whatever the evaluator and the sweep's jobs, and a resume after a kill is the uncut run."""

import json
import signal
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import pytest

from gaframe import EngineSetup, GaframeError, TableLayout
from gaframe_ga.crowding import DeterministicCrowding
from gaframe_ga.operators import BitFlip, OnePoint
from gaframe_ga.replacement import RestrictedTournament
from gaframe_selection.schemes import Tournament

LAYOUT = TableLayout(6, 2, 1)
GAFRAME = Path(sys.executable).with_name("gaframe")


def engine(seed=0, population=40, crossover_rate=0.9, mutation_rate=0.05, **options):
    return DeterministicCrowding(EngineSetup(
        layout=LAYOUT, population=population, selection=None, crossover=OnePoint(), mutation=BitFlip(),
        crossover_rate=crossover_rate, mutation_rate=mutation_rate, elitism=1, rng=np.random.default_rng(seed),
    ), **options)


def onemax(pop):
    return pop.mean(axis=1)


def test_without_variation_every_child_is_its_own_parent():
    """No crossover, no mutation: child i is matched to parent i and is its copy."""
    e = engine(crossover_rate=0.0, mutation_rate=0.0, population=9)  # odd: one parent has no mate
    first = e.ask().copy()
    e.tell(onemax(first))
    assert np.array_equal(e.ask(), first) and np.array_equal(e.parents, first)


def test_each_child_is_matched_to_its_nearer_parent():
    e = engine(mutation_rate=0.0, crossover_rate=1.0)
    e.tell(onemax(e.ask()))
    parents, children = e.parents, e.ask()
    for i in range(len(children)):
        # child i is built from parent i and one mate; it is no farther from parent i than from that mate
        mates = [j for j in range(len(parents)) if j != i and np.all((children[i] == parents[i])
                                                                     | (children[i] == parents[j]))]
        assert mates
        assert min(np.count_nonzero(children[i] != parents[i]) - np.count_nonzero(children[i] != parents[j])
                   for j in mates) <= 0


@pytest.mark.parametrize("ties, replaced", [("child", True), ("parent", False)])
def test_a_child_as_fit_as_its_parent_replaces_it_only_when_ties_go_to_the_child(ties, replaced):
    e = engine(**{"ties": ties})
    e.tell(np.ones(40))
    children = e.ask().copy()
    before = e.parents.copy()
    e.tell(np.ones(40))  # every child exactly as fit as its parent
    assert np.array_equal(e.parents, children if replaced else before)
    children = e.ask().copy()
    kept = e.parents.copy()
    e.tell(np.zeros(40))  # every child worse: no parent leaves
    assert np.array_equal(e.parents, kept) and not np.array_equal(e.parents, children)


def test_onemax_improves_and_the_parents_best_never_falls():
    e = engine()
    best = []
    for _ in range(80):
        f = onemax(e.ask())
        e.tell(f)
        best.append(e.parent_fitness.max())
    assert all(b >= a for a, b in zip(best, best[1:]))
    assert best[-1] > 0.85 and best[0] < 0.75


def test_the_state_is_plain_data_and_round_trips_from_any_generation(round_trips):
    round_trips(lambda seed: engine(seed=seed), ("parents", "parent_fitness"))


def test_bad_options_and_states_name_the_engine():
    with pytest.raises(GaframeError, match="crowding engine: ties must be"):
        engine(ties="mutant")
    e = engine()
    e.tell(onemax(e.ask()))
    state = e.state()
    state["parents"] = state["parents"][:3]
    with pytest.raises(GaframeError, match="crowding engine: checkpoint parents"):
        engine().restore(state)


MAZE = ("--env", "maze", "-m", "3", "--fitness", "collected", "--quiet")
ENGINES = pytest.mark.parametrize("name", ["crowding", "restricted-tournament", "plus-selection"])


@ENGINES
def test_same_seed_same_run_whatever_the_evaluator_and_the_sweep_jobs(tmp_path, name):
    from gaframe.runtime.config import RunConfig
    from gaframe.runtime.run import Run

    runs = [Run(RunConfig(env="maze", series_length=3, fitness="collected", engine=name, generations=12,
                          rounds=2, seed=5, evaluator=evaluator), write=False) for evaluator in ("serial", "processes")]
    for run in runs:
        run.execute()
    assert [dict(r, seconds=0) for r in runs[0].history] == [dict(r, seconds=0) for r in runs[1].history]
    assert runs[0].evaluations == runs[1].evaluations and np.array_equal(runs[0].best_genome, runs[1].best_genome)
    assert runs[0].round == 2  # m = 3 never solves: both rounds were played
    summaries = []
    for jobs in (1, 2):
        out = tmp_path / f"sweep-{jobs}"
        done = subprocess.run([str(GAFRAME), "sweep", "--env", "maze", "--seeds", "3", "--vary", "series_length=4",
                               "--vary", f"engine={name}|generational", "--vary", "fitness=collected",
                               "--generations", "15", "--out", str(out), "--jobs", str(jobs)],
                              capture_output=True, text=True)
        assert done.returncode == 0, done.stderr
        summaries.append([line.split(",")[:4] for line in (out / "summary.csv").read_text().splitlines()])
    assert summaries[0] == summaries[1]


@ENGINES
def test_resume_after_a_kill_gives_the_uncut_run(tmp_path, name):
    args = [*MAZE, "--engine", name, "--seed", "2", "--generations", "150", "--rounds", "2", "--evaluator", "serial"]
    out = tmp_path / "cut"
    proc = subprocess.Popen([str(GAFRAME), "run", *args, "--out", str(out)], stderr=subprocess.PIPE, text=True)
    from gaframe.runtime.directory import RunDirectory

    deadline, seen = time.time() + 120, 0
    while time.time() < deadline and proc.poll() is None:
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                seen = RunDirectory.open(out).read_checkpoint()[1]["rounds"]["round"]
        except Exception:  # noqa: BLE001  (not written yet)
            seen = 0
        if seen >= 1 and (out / "history.csv").exists():
            break
        time.sleep(0.02)
    proc.send_signal(signal.SIGKILL)
    proc.communicate(timeout=30)
    assert not (out / "result.json").exists(), "the run ended before the kill: lengthen it"
    resumed = subprocess.run([str(GAFRAME), "resume", str(out), "--quiet"], capture_output=True, text=True)
    assert resumed.returncode == 0, resumed.stderr
    whole = tmp_path / "whole"
    assert subprocess.run([str(GAFRAME), "run", *args, "--out", str(whole)]).returncode == 0
    rows = lambda path: [r.split(",")[:6] for r in (path / "history.csv").read_text().splitlines()]  # noqa: E731
    assert rows(out) == rows(whole)
    assert (out / "elitist.json").read_text() == (whole / "elitist.json").read_text()
    a, b = (json.loads((p / "result.json").read_text()) for p in (out, whole))
    for key in ("best_fitness", "generations", "evaluations", "round", "round_starts"):
        assert a[key] == b[key], key


@pytest.mark.parametrize("name, option, message", [
    ("crowding", "ties=mutant", "crowding engine: ties must be 'child' or 'parent', got 'mutant'"),
    ("restricted-tournament", "ties=mutant", "restricted-tournament engine: ties must be 'child' or 'parent', got 'mutant'"),
    ("restricted-tournament", "window=101",
     "restricted-tournament engine: window must be an integer in [1, 100] (the population), got 101"),
    ("plus-selection", "ties=mutant", "plus-selection engine: ties must be 'child' or 'parent', got 'mutant'"),
    ("plus-selection", "mates=0", "plus-selection engine: mates must be an integer in [1, 100] (the population), got 0"),
    ("restricted-tournament", "mates=0",
     "restricted-tournament engine: mates must be an integer in [1, 100] (the population), got 0"),
])
def test_a_bad_option_is_one_line_exit_2(tmp_path, name, option, message):
    done = subprocess.run([str(GAFRAME), "run", *MAZE, "--engine", name, "--set", f"engine.{option}",
                           "--out", str(tmp_path / "r")], capture_output=True, text=True)
    assert done.returncode == 2 and done.stderr.strip().splitlines() == [f"error: {message}"]
    assert not (tmp_path / "r").exists()


# -- restricted tournament replacement -------------------------------------------------------


def rtr(seed=0, population=40, **options):
    return RestrictedTournament(EngineSetup(
        layout=LAYOUT, population=population, selection=Tournament(3), crossover=OnePoint(), mutation=BitFlip(),
        crossover_rate=0.9, mutation_rate=0.05, elitism=1, rng=np.random.default_rng(seed),
    ), **options)


def test_with_the_whole_population_as_window_a_child_replaces_its_nearest_member():
    e = rtr(window=40)
    e.tell(np.zeros(40))
    members = e.members.copy()
    children = e.ask().copy()
    fitness = np.full(40, -1.0)
    fitness[7] = 1.0  # only child 7 is fitter than anyone
    e.tell(fitness)
    distance = np.count_nonzero(members != children[7], axis=1)
    changed = np.flatnonzero((e.members != members).any(axis=1))
    assert list(changed) == [int(np.argmin(distance))] and e.member_fitness[changed[0]] == 1.0


@pytest.mark.parametrize("ties, replaced", [("child", True), ("parent", False)])
def test_rtr_ties_go_to_the_child_only_when_asked_and_a_worse_child_never_enters(ties, replaced):
    e = rtr(window=40, ties=ties)
    e.tell(np.ones(40))
    before = e.members.copy()
    e.tell(np.ones(40))  # every child as fit as every member
    assert (not np.array_equal(e.members, before)) is replaced
    kept = e.members.copy()
    e.tell(np.zeros(40))
    assert np.array_equal(e.members, kept)


def test_rtr_onemax_improves_the_members_best_never_falls_and_the_state_round_trips():
    e = rtr(seed=4)
    best = []
    for generation in range(60):
        if generation in (0, 1, 7):
            copy = rtr(seed=99)
            copy.restore({k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in e.state().items()})
            for _ in range(3):
                f = onemax(e.ask())
                assert np.array_equal(copy.ask(), e.ask())
                copy.tell(f)
                e.tell(f)
            assert np.array_equal(copy.members, e.members) and copy.generation == e.generation
        f = onemax(e.ask())
        e.tell(f)
        best.append(e.member_fitness.max())
    assert all(b >= a for a, b in zip(best, best[1:])) and best[-1] > 0.85
    state = e.state()
    state["member_fitness"] = state["member_fitness"][:5]
    with pytest.raises(GaframeError, match="restricted-tournament engine: checkpoint members"):
        rtr().restore(state)
