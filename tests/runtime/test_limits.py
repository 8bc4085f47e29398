"""Episodes that never end: a step or time limit stops the run with one line saying where.

The games are real ones from tests/plugins/gaframe-broken: ``never-ends`` never ends an
episode, ``hangs-in-step`` loops forever inside ``step`` for a table that answers code 5
with action 3, ``raises-mid-episode`` raises on the third step for a table that answers
code 9 with action 1. The line names the environment, the genome's index in the
population, the generation (as history.csv counts them) and the episode's reset seed,
so the plugin's author can replay exactly that episode.
"""

import re
import time

import numpy as np
import pytest

from gaframe import PluginError
from gaframe.runtime.config import RunConfig
from gaframe.runtime.run import Run

pytestmark = pytest.mark.usefixtures("broken_plugin")

DIST = "gaframe-broken 0.0.1"
FAST = ("--population", "20", "--generations", "3", "--seed", "1", "--quiet")


def refused(result, *expected):
    """Exit 2, no traceback, and stderr exactly one line ``error: ...`` holding each of ``expected``."""
    code, _out, err = result
    assert code == 2, err
    assert "Traceback" not in err and err.strip().splitlines() == [err.strip()], err
    line = err.strip()
    assert line.startswith("error: "), line
    for text in expected:
        assert text in line, f"{text!r} not in {line!r}"
    return line


def who(kind, name):
    return f"{kind} {name!r} ({DIST})"


def population(env, seed=1, size=20):
    """The tables of the first generation of a run with this seed (nothing is played)."""
    run = Run(RunConfig(env=env, seed=seed, population=size, generations=3), None)
    return run.layout.decode(run.engine.ask())


def named_genome(line):
    return int(re.search(r"\(genome (\d+), generation (\d+)", line).group(1))


def test_an_episode_that_never_ends_hits_the_step_limit(gaframe, tmp_path):
    out = tmp_path / "r"
    line = refused(gaframe("run", "--env", "never-ends", "--max-steps", "500", "--evaluator", "serial",
                           "--out", str(out), *FAST),
                   who("environment", "never-ends"), "did not end within 500 steps", "--max-steps N",
                   "(genome 0, generation 1, episode seed ", "no run directory was kept")
    assert not out.exists(), line


@pytest.mark.parametrize("evaluator", ["serial", "processes"])
def test_a_step_that_never_returns_is_stopped_and_the_genome_named(gaframe, tmp_path, evaluator):
    out = tmp_path / "r"
    start = time.monotonic()
    line = refused(gaframe("run", "--env", "hangs-in-step", "--episode-seconds", "1", "--evaluator", evaluator,
                           "--out", str(out), *FAST),
                   who("environment", "hangs-in-step"), "a step did not return within 1 s", "--episode-seconds S",
                   "generation 1, episode seed ")
    assert time.monotonic() - start < 30
    tables = population("hangs-in-step")
    genome = named_genome(line)
    assert tables[genome][5][0] == 3, f"genome {genome} does not answer code 5 with action 3: {line}"
    assert not out.exists()


def test_a_plugin_bug_mid_run_names_genome_and_generation_and_keeps_the_checkpoint(gaframe, tmp_path):
    out = tmp_path / "r"
    line = refused(gaframe("run", "--env", "raises-mid-episode", "--evaluator", "serial", "--out", str(out),
                           "--population", "20", "--generations", "5", "--seed", "1", "--quiet"),
                   who("environment", "raises-mid-episode"), "raised ZeroDivisionError: division by zero in step(1)",
                   "episode seed ", "is intact", f"gaframe resume {out}")
    generation = int(re.search(r"generation (\d+), episode seed", line).group(1))
    assert f"the checkpoint of generation {generation - 1} in" in line
    assert (out / "checkpoint.npz").exists()


@pytest.mark.parametrize("evaluator,options", [("serial", {}), ("processes", {"workers": 2}),
                                               ("dask", {"workers": 2, "chunks_per_worker": 2})])
def test_an_evaluator_names_the_genome_a_step_raised_for_by_its_place_in_the_population(evaluator, options):
    """Whatever the evaluator splits the population into (the Dask evaluator deals it out to its chunks
    like cards), the error names the one genome of the population that raises, not its place in a chunk."""
    from gaframe import get_registry

    run = Run(RunConfig(env="raises-mid-episode", seed=1, population=20, generations=3), None)
    task, seed = run.composition.problem.task(), 123
    genomes = np.concatenate([run.engine.ask() for _ in range(4)])
    raises = np.array([_raises(task, g, seed) for g in genomes])
    assert raises.any() and not raises.all()
    population = np.stack([genomes[~raises][i] for i in range(19)])
    population = np.insert(population, 13, genomes[raises][0], axis=0)  # genome 13 alone raises
    made = get_registry().create("evaluator", evaluator, options, problem=run.composition.problem)
    try:
        with pytest.raises(PluginError) as caught:
            made.evaluate(population, seed)
    finally:
        made.close()
    assert caught.value.where["genome"] == 13, str(caught.value)


def _raises(task, genome, seed):
    try:
        task.evaluate(genome[None], seed)
    except PluginError:
        return True
    return False


def test_the_limits_are_checked_as_they_enter(gaframe, tmp_path):
    refused(gaframe("run", "--env", "nibble", "--max-steps", "0", "--out", str(tmp_path / "a"), *FAST),
            "max-steps must be an integer >= 1, got 0")
    refused(gaframe("run", "--env", "nibble", "--episode-seconds", "nan", "--out", str(tmp_path / "b"), *FAST),
            "episode-seconds must be a number >= 0 (0: no limit), got nan")
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()


def test_a_resume_may_raise_the_limits_without_replaying_anything_else(gaframe, tmp_path):
    out = tmp_path / "r"
    assert gaframe("run", "--env", "nibble", "--out", str(out), "--evaluator", "serial", *FAST).code == 0
    config = (out / "config.toml").read_text()
    assert "max_steps = 1000000" in config and "episode_seconds = 60.0" in config
    (out / "config.toml").write_text(config.replace("max_steps = 1000000", "max_steps = 5000")
                                     .replace("episode_seconds = 60.0", "episode_seconds = 120.0"))
    code, _out, err = gaframe("resume", str(out), "--generations", "4", "--quiet")
    assert code == 0, err
