"""A plugin written as gaframe 0.1 documented one still runs on 0.2, saying each deprecation once.

tests/plugins/gaframe-classic is frozen at the 0.1 contract: ``gaframe_variation_operators``
with ``OperatorSpec``, an engine factory taking ``layout=, population=, ...``, specs without
``environments=``, a ``rollout_batch`` without ``supports_batch``, and observers reading
``run.config``, ``run.directory.path``, ``run.layout`` and ``run.task``.

The runs are fresh ``gaframe`` processes, as a user starts them: a deprecation is said
once per process, so each run must say each of its deprecations exactly once.
"""

import json
import os
import subprocess
import sys

import pytest

from gaframe.runtime.directory import RunDirectory

FAST = ("--evaluator", "serial", "--population", "20", "--generations", "3", "--seed", "1")

#: Each 0.1 contract the plugin uses, and the words its deprecation says.
HOOK = "gaframe-classic:classic (gaframe-classic 0.1.0): gaframe_variation_operators is deprecated since gaframe 0.2"
BATCH = ("environment 'classic-echo' (gaframe-classic 0.1.0): rollout_batch without supports_batch(perception, "
         "codec) is deprecated since gaframe 0.2")
ENGINE = ("engine 'classic-random-search' (gaframe-classic 0.1.0): an engine factory taking layout=, population=, "
          "... is deprecated since gaframe 0.2")
TASK = "run.task in an observer hook is deprecated since gaframe 0.2"

RUNS = {
    "random-search": (("--engine", "classic-random-search", "--crossover", "classic-hux"), [HOOK, BATCH, ENGINE, TASK]),
    "generational": (("--crossover", "classic-hux", "--selection", "classic-boltzmann"), [HOOK, BATCH, TASK]),
}


def fresh_gaframe(folder, *args):
    """``gaframe ARGS`` in a new process that sees the classic plugin and the venv's, no other test plugin."""
    others = [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p and not p.startswith(
        str(folder.parent))]
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(folder), *others]))
    code = "import sys; from gaframe.cli import main; main(sys.argv[1:])"
    return subprocess.run([sys.executable, "-c", code, *map(str, args)], capture_output=True, text=True, env=env)


@pytest.mark.parametrize("name", RUNS)
def test_a_01_plugin_runs_and_says_each_deprecation_once(classic_plugin, tmp_path, name):
    args, said = RUNS[name]
    out = tmp_path / name
    done = fresh_gaframe(classic_plugin, "run", "--env", "classic-echo", *args, *FAST, "--quiet", "--out", out)
    assert done.returncode == 0, done.stderr
    assert "Traceback" not in done.stderr and done.stdout == ""
    lines = done.stderr.splitlines()
    for line in lines:
        assert line.startswith("warning: ") and "is deprecated since gaframe 0.2" in line, done.stderr
    for text in said:
        assert sum(text in line for line in lines) == 1, f"{text!r} not said exactly once:\n{done.stderr}"
    assert len(lines) == len(said), done.stderr

    result = json.loads((out / "result.json").read_text())
    history = RunDirectory.open(out).read_history()
    assert result["generations"] == 3 and [row["generation"] for row in history] == [1, 2, 3]
    assert result["evaluations"] == 60  # echo is not deterministic: every genome of every generation is played
    assert result["versions"]["gaframe-classic"] == "0.1.0"
    assert result["evaluation_path"] == "batch"  # 0.1: the batch path plays the game's own perception and codec
    assert 0.0 <= result["best_fitness"] <= 1.0
    assert result["best_fitness"] == pytest.approx(max(row["best"] for row in history), abs=1e-6)
    elitist = json.loads((out / "elitist.json").read_text())
    assert len(elitist["bits"]) == 8 * 2 and elitist["fitness"] == result["best_fitness"]


def test_the_01_observers_see_the_run(classic_plugin, tmp_path):
    out = tmp_path / "run"
    done = fresh_gaframe(classic_plugin, "run", "--env", "classic-echo", *FAST, "--quiet", "--out", out)
    assert done.returncode == 0, done.stderr
    noted = (out / "classic-observer.txt").read_text().splitlines()
    assert noted[:3] == [f"started classic-echo in {out}", "layout n=3 k=2 m=1 entries=8",
                         "task EchoEnv EchoPerception EchoCodec"]
    history = RunDirectory.open(out).read_history()
    generations = [line.split() for line in noted[3:]]
    assert [int(g[1]) for g in generations] == [row["generation"] for row in history] == [1, 2, 3]
    assert [float(g[3]) for g in generations] == pytest.approx([row["best"] for row in history], abs=1e-6)
    assert [int(g[5]) for g in generations] == [row["evaluations"] for row in history]


def test_the_01_batch_path_gives_what_the_reference_path_gives(classic_plugin, tmp_path):
    runs = {}
    for rollout in ("auto", "reference"):
        out = tmp_path / rollout
        done = fresh_gaframe(classic_plugin, "run", "--env", "classic-echo", "--crossover", "classic-hux",
                             *FAST, "--rollout", rollout, "--quiet", "--out", out)
        assert done.returncode == 0, done.stderr
        result = json.loads((out / "result.json").read_text())
        history = [{k: v for k, v in row.items() if k != "seconds"} for row in RunDirectory.open(out).read_history()]
        runs[rollout] = (result["evaluation_path"], result["best_fitness"], history,
                         json.loads((out / "elitist.json").read_text())["bits"])
    assert runs["auto"][0] == "batch" and runs["reference"][0] == "reference"
    assert runs["auto"][1:] == runs["reference"][1:]


def test_plugins_lists_the_01_components_and_the_deprecated_hook(classic_plugin, gaframe):
    listing = gaframe("plugins")
    assert listing.code == 0
    for name in ("classic-echo", "classic-echo-code", "classic-echo-actions", "classic-echo-score",
                 "classic-boltzmann", "classic-random-search", "classic-hux"):
        assert f"  {name} " in listing.out, name
    assert "deprecated (still working):" in listing.out
    assert HOOK in listing.out.split("deprecated (still working):", 1)[1]
