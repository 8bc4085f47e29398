"""Kernel 0.2's contract, mistake by mistake, with the real broken distribution tests/plugins/gaframe-broken.

Every value a plugin hands the kernel is checked where it enters. Each mistake gives
one line on stderr, ``error: ...``, naming the component, its distribution and version,
what was wrong and the offending value; exit status 2; no traceback; a run that fails in
its first generation leaves no run directory, a later failure keeps the last checkpoint
and says how to resume. The conformance kit (``gaframe.testing.check_plugin``) catches
each mistake too, as an AssertionError.
"""

import json
import os
import subprocess
import sys

import pytest

from gaframe.runtime.registry import get_registry
from gaframe.runtime.directory import RunDirectory
from gaframe.testing import check_plugin

pytestmark = pytest.mark.usefixtures("broken_plugin")

DIST = "gaframe-broken 0.0.1"
FAST = ("--population", "10", "--generations", "3", "--seed", "1", "--quiet")
SERIAL = ("--evaluator", "serial", *FAST)


def refused(result, *expected):
    """Exit 2, no traceback, and stderr exactly one line ``error: ...`` holding each of ``expected``."""
    code, _out, err = result
    assert code == 2, err
    assert "Traceback" not in err
    errors = [line for line in err.splitlines() if line.startswith("error: ")]
    assert len(errors) == 1, err
    line = errors[0]
    for text in expected:
        assert text in line, f"{text!r} not in {line!r}"
    assert err.strip().splitlines() == [line], f"stderr holds more than the error line:\n{err}"
    return line


def who(kind, name, dist=DIST):
    return f"{kind} {name!r} ({dist})"


# A mistake a run meets: the `gaframe run` arguments, and what its one line must hold.
RUN_MISTAKES = [
    pytest.param(("--env", "nibble", "--perception", "off-by-one"),
                 [who("perception", "off-by-one"), "returned code 16", "[0, 16)"], id="1-code-2**n"),
    pytest.param(("--env", "nibble", "--perception", "float-code"),
                 [who("perception", "float-code"), "int code", "got 0.0"], id="2-float-code"),
    pytest.param(("--env", "nibble", "--perception", "minus-one"),
                 [who("perception", "minus-one"), "returned code -1", "[0, 16)"], id="3-code-minus-one"),
    pytest.param(("--env", "old-gym-step"),
                 [who("environment", "old-gym-step"), "(observation, reward, terminated, truncated, info dict)",
                  "old gym's (obs, reward, done, info)", "{'t': 1}) (tuple)"], id="4-step-4-tuple"),
    pytest.param(("--env", "old-gym-reset"),
                 [who("environment", "old-gym-reset"), "(observation, info dict)", "got 0 (",
                  "returns only the observation"], id="5-reset-observation-only"),
    pytest.param(("--env", "nibble", "--fitness", "two-columns"),
                 [who("fitness", "two-columns"), "one value per episode", "shape (10,)", "got shape (10, 2)"],
                 id="6-fitness-shape"),
    pytest.param(("--env", "nibble", "--fitness", "finish-bonus"),
                 [who("fitness", "finish-bonus"), "1.5", "[0, 1]"], id="7-fitness-1.5"),
    pytest.param(("--env", "nibble", "--fitness", "zero-over-zero"),
                 [who("fitness", "zero-over-zero"), "nan", "[0, 1]"], id="8-fitness-nan"),
    pytest.param(("--env", "nibble", "--selection", "past-the-end"),
                 [who("selection", "past-the-end"), "index 10 outside the population [0, 10)"],
                 id="9-selection-index"),
    pytest.param(("--env", "nibble", "--crossover", "int-mask"),
                 [who("crossover", "int-mask"), "bool swap mask", "int64"], id="10-crossover-int-mask"),
    pytest.param(("--env", "nibble", "--mutation", "float-bits"),
                 [who("mutation", "float-bits"), "uint8", "float64"], id="11-mutation-float"),
    pytest.param(("--env", "nibble", "--mutation", "in-place"),
                 [who("mutation", "in-place"), "returned its input", "in place"], id="12-mutation-in-place"),
    pytest.param(("--env", "nibble", "--engine", "float-genomes"),
                 [who("engine", "float-genomes"), "ask()", "uint8", "float64"], id="13-engine-float"),
    pytest.param(("--env", "vehicle", "--perception", "item-direction"),
                 ["perception 'item-direction' (gaframe-maze ", "made for maze, not for 'vehicle'"],
                 id="14-declared-for-another-game"),
    pytest.param(("--env", "vehicle", "--perception", "int-observation"),
                 [who("perception", "int-observation"), "TypeError", "on observation (", "made for this game"],
                 id="14-raises-on-another-game"),
    pytest.param(("--env", "nibble", "--selection", "bug-in-init", "--set", "selection.size=4"),
                 [who("selection", "bug-in-init"), "raised TypeError", "_ranks()", "while being built"],
                 id="16-typeerror-in-init"),
    pytest.param(("--env", "batch-short-rows"),
                 [who("environment", "batch-short-rows"), "rollout_batch", "shape (10,)", "shape (9,)"],
                 id="18-batch-rows"),
    pytest.param(("--env", "numpy-refuses"),
                 [who("environment", "numpy-refuses"), "raised ValueError: high <= 0 in reset (at game.py:"],
                 id="28-numpy-raises-at-the-plugins-line"),
    pytest.param(("--env", "batch-half-steps"),
                 [who("environment", "batch-half-steps"), "rollout_batch", "whole step counts"], id="18-batch-half-steps"),
    pytest.param(("--env", "misdeclared-default"),
                 [who("environment", "misdeclared-default"), "names perception 'nibble-code-typo' (gaframe-broken",
                  "as its default", "environments=('nibbel',)", "leaves out 'misdeclared-default'"],
                 id="21-default-declared-for-another-game"),
    pytest.param(("--env", "missing-default-codec"),
                 [who("environment", "missing-default-codec"), "names codec 'nibble-answerz' as its default",
                  "no installed plugin registers", "gaframe_action_codecs"], id="22-default-registered-by-nobody"),
    pytest.param(("--env", "nibble", "--set", "length=[5, 7]"),
                 ["environment 'nibble'", "option 'length' takes one value", "length: int", "[5, 7]"],
                 id="23-a-list-for-one-value"),
    pytest.param(("--env", "nibble", "--fitness", "reads-missing-column"),
                 [who("fitness", "reads-missing-column"), "raised KeyError: 'score'", "the episodes' info has ['t']"],
                 id="24-fitness-reads-a-missing-column"),
]


@pytest.mark.parametrize("args, expected", RUN_MISTAKES)
def test_a_run_meets_the_mistake_and_says_it_in_one_line(gaframe, tmp_path, args, expected):
    out = tmp_path / "run"
    line = refused(gaframe("run", *args, *SERIAL, "--out", out), *expected)
    assert not out.exists(), f"a run that fails in its first generation left {out}"
    assert "has no option" not in line and "unknown" not in line


@pytest.mark.parametrize("component, expected", [
    (("--perception", "off-by-one"), [who("perception", "off-by-one"), "returned code 16", "generation 1"]),
    (("--codec", "answers-but-three"), [who("codec", "answers-but-three"), "raised KeyError: 3 in decode",
                                        "generation 1"]),
])
def test_the_batch_path_hides_no_perception_or_codec_bug_past_generation_1(gaframe, tmp_path, component, expected):
    """The game's batch path never calls the run's perception and codec: the reference episode the run
    plays after its first generation does, and its bug stops the run there, not after generation 30."""
    out = tmp_path / "run"
    line = refused(gaframe("run", "--env", "batch-plays-its-own", *component, "--evaluator", "serial",
                           "--population", "10", "--generations", "30", "--seed", "1", "--quiet", "--out", out),
                   *expected, "the reference episode a run on the batch path plays after its first generation")
    assert not out.exists(), line
    assert gaframe("run", "--env", "batch-plays-its-own", *SERIAL, "--out", tmp_path / "fine").code == 0


def test_a_nan_fitness_prints_no_numpy_warning(gaframe, tmp_path):
    code, _out, err = gaframe("run", "--env", "nibble", "--fitness", "zero-over-zero", *SERIAL,
                              "--out", tmp_path / "run")
    assert code == 2
    for text in ("All-NaN slice", "RuntimeWarning", "invalid value encountered"):
        assert text not in err, err


def test_an_evaluator_that_returns_too_few_values(gaframe, tmp_path):
    out = tmp_path / "run"
    refused(gaframe("run", "--env", "nibble", "--evaluator", "drops-the-last", *FAST, "--out", out),
            who("evaluator", "drops-the-last"), "shape (10,)", "got shape (9,)")
    assert not out.exists()


def test_a_failure_in_generation_3_keeps_the_checkpoint_and_says_how_to_resume(gaframe, tmp_path):
    out = tmp_path / "run"
    line = refused(gaframe("run", "--env", "nibble", "--selection", "breaks-in-generation-3", *SERIAL,
                           "--generations", "4", "--out", out),
                   who("selection", "breaks-in-generation-3"), "index 10 outside the population",
                   f"gaframe resume {out}")
    assert (out / "checkpoint.npz").is_file()
    _arrays, meta = RunDirectory.open(out).read_checkpoint()
    assert meta["engine"]["generation"] == 2 and [row["generation"] for row in meta["history"]] == [1, 2]
    assert "generation 2" in line
    assert not (out / "result.json").exists()
    # as the message says: a new selection object works for two more generations, so resuming finishes
    code, _out, err = gaframe("resume", out, "--quiet")
    assert code == 0, err
    assert RunDirectory.open(out).read_json("result.json")["generations"] == 4


def test_a_misspelled_or_undecorated_hook_is_reported_at_load_time(gaframe, tmp_path):
    with pytest.warns(UserWarning) as record:
        get_registry(refresh=True)
    warned = [str(w.message) for w in record]
    assert any("gaframe-broken:misspelled (gaframe-broken 0.0.1)" in m and "gaframe_selection_scheme is not a "
               "gaframe hook" in m and "did you mean gaframe_selection_schemes?" in m for m in warned), warned
    assert any("gaframe-broken:undecorated (gaframe-broken 0.0.1)" in m and "gaframe_selection_schemes lacks "
               "the @gaframe.hookimpl decorator" in m for m in warned), warned
    # each warning points at the plugin's function, where a test's warning summary shows it, not at gaframe
    places = {os.path.basename(w.filename) for w in record if "gaframe-broken:" in str(w.message)}
    assert places == {"misspelled.py", "undecorated.py"}, places

    listing = gaframe("plugins")
    assert listing.code == 0
    failed = listing.out.split("failed to load:\n", 1)[1]
    assert f"{DIST}: gaframe_selection_scheme is not a gaframe hook" in failed
    assert "did you mean gaframe_selection_schemes?" in failed
    assert f"{DIST}: gaframe_selection_schemes lacks the @gaframe.hookimpl decorator" in failed
    assert "misspelled-hook" not in listing.out and "undecorated-hook" not in listing.out

    out = tmp_path / "run"
    refused(gaframe("run", "--env", "nibble", "--selection", "misspelled-hook", *SERIAL, "--out", out),
            "unknown selection 'misspelled-hook'", "plugin problems at load time: gaframe-broken:misspelled "
            "(gaframe-broken 0.0.1): gaframe_selection_scheme is not a gaframe hook", "gaframe plugins")
    assert not out.exists()


def test_a_fresh_gaframe_warns_about_the_hooks_in_one_line_each():
    code = "from gaframe.cli import main; main(['plugins'])"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=dict(os.environ))
    assert done.returncode == 0, done.stderr
    assert "Traceback" not in done.stderr
    assert all(line.startswith("warning: ") for line in done.stderr.splitlines()), done.stderr
    assert [line for line in done.stderr.splitlines() if DIST in line] == [
        "warning: gaframe plugin gaframe-broken:misspelled (gaframe-broken 0.0.1): gaframe_selection_scheme is "
        "not a gaframe hook, so gaframe never calls it; did you mean gaframe_selection_schemes?",
        "warning: gaframe plugin gaframe-broken:undecorated (gaframe-broken 0.0.1): gaframe_selection_schemes "
        "lacks the @gaframe.hookimpl decorator, so gaframe never calls it",
    ]


# What the conformance kit must say about each mistake: check_plugin(kind, name, **options).
KIT_MISTAKES = [
    pytest.param("perception", "off-by-one", {}, "code 16", id="1-code-2**n"),
    pytest.param("perception", "float-code", {}, "int code", id="2-float-code"),
    pytest.param("perception", "minus-one", {}, "code -1", id="3-code-minus-one"),
    pytest.param("environment", "old-gym-step", {}, "old gym's (obs, reward, done, info)", id="4-step-4-tuple"),
    pytest.param("environment", "old-gym-reset", {}, "returns only the observation", id="5-reset-observation-only"),
    pytest.param("fitness", "two-columns", {}, "one value per episode", id="6-fitness-shape"),
    pytest.param("fitness", "finish-bonus", {}, "1.5", id="7-fitness-1.5"),
    pytest.param("fitness", "zero-over-zero", {}, "nan", id="8-fitness-nan"),
    pytest.param("selection", "past-the-end", {}, "outside the population", id="9-selection-index"),
    pytest.param("crossover", "int-mask", {}, "bool swap mask", id="10-crossover-int-mask"),
    pytest.param("mutation", "float-bits", {}, "uint8", id="11-mutation-float"),
    pytest.param("mutation", "in-place", {}, "in place", id="12-mutation-in-place"),
    pytest.param("engine", "float-genomes", {}, "uint8", id="13-engine-float"),
    pytest.param("engine", "claims-fresh", {}, "declares fresh_arrays, but ask() of generation 0 was changed",
                 id="13-engine-claims-fresh-arrays"),
    pytest.param("perception", "item-direction", {"env": "vehicle"}, "made for maze",
                 id="14-declared-for-another-game"),
    pytest.param("perception", "int-observation", {"env": "vehicle"}, "TypeError", id="14-raises-on-another-game"),
    pytest.param("selection", "misspelled-hook", {}, "gaframe_selection_schemes", id="15-misspelled-hook"),
    pytest.param("selection", "undecorated-hook", {}, "@gaframe.hookimpl", id="15-undecorated-hook"),
    pytest.param("selection", "bug-in-init", {}, "TypeError", id="16-typeerror-in-init"),
    pytest.param("environment", "falsely-deterministic", {}, "declared deterministic",
                 id="17-deterministic-depends-on-seed"),
    pytest.param("environment", "batch-info-columns", {}, "info columns", id="18-batch-info-columns"),
    pytest.param("environment", "batch-short-rows", {}, "Episodes.steps must have shape", id="18-batch-rows"),
    pytest.param("selection", "breaks-in-generation-3", {}, "outside the population", id="19-breaks-later"),
    pytest.param("evaluator", "drops-the-last", {"env": "nibble"}, "one value per", id="20-evaluator-count"),
    pytest.param("environment", "misdeclared-default", {}, "leaves out 'misdeclared-default'",
                 id="21-default-declared-for-another-game"),
    pytest.param("environment", "missing-default-codec", {}, "names codec 'nibble-answerz' as its default",
                 id="22-default-registered-by-nobody"),
    pytest.param("environment", "nibble", {"length": [5, 7]}, "takes one value", id="23-a-list-for-one-value"),
    pytest.param("fitness", "reads-missing-column", {}, "raised KeyError: 'score' (the episodes' info has ['t'])",
                 id="24-fitness-reads-a-missing-column"),
    # the component at fault is named, whichever was checked: here the game's perception, not the game
    pytest.param("environment", "blames-the-perception", {},
                 "perception 'off-by-one' (gaframe-broken 0.0.1): returned code 16", id="25-the-culprit-is-named"),
    pytest.param("codec", "nibble-answers", {"env": "blames-the-perception"},
                 "perception 'off-by-one' (gaframe-broken 0.0.1): returned code 16", id="25-the-culprit-is-named-2"),
    pytest.param("environment", "supports-batch-raises", {},
                 "raised ZeroDivisionError: division by zero in supports_batch", id="26-supports-batch-raises"),
    # a random game's batch path is compared with its reference path on average, as a deterministic one is
    # draw for draw
    pytest.param("environment", "batch-says-won", {}, "rollout_batch reward averages 8 over 24 episodes",
                 id="27-batch-path-reports-wins"),
    pytest.param("environment", "batch-half-steps", {}, "whole step counts", id="18-batch-half-steps"),
    # what gaframe replay and a run's last picture call: met by the kit, not at the end of a run
    pytest.param("environment", "renders-badly", {}, "raised RuntimeError: no canvas in render()",
                 id="29-render-raises"),
    pytest.param("environment", "draws-nothing", {}, "draw(episodes, path) wrote nothing at path",
                 id="29-draw-writes-nothing"),
]


@pytest.mark.filterwarnings("ignore:invalid value encountered:RuntimeWarning")
@pytest.mark.parametrize("kind, name, options, message", KIT_MISTAKES)
def test_the_conformance_kit_catches_the_mistake(kind, name, options, message):
    with pytest.raises(AssertionError) as info:
        check_plugin(kind, name, **options)
    assert message in str(info.value)


@pytest.mark.parametrize("kind, name", [("environment", "nibble"), ("environment", "qualified-default"),
                                        ("environment", "draws-with-envs"), ("perception", "nibble-code"),
                                        ("codec", "nibble-answers"), ("fitness", "nibble-score")])
def test_the_game_the_mistakes_are_made_on_conforms(kind, name):
    check_plugin(kind, name)


def test_check_environment_reports_what_the_game_raised_as_a_failure():
    """Called on the objects themselves, as a plugin's own test does: an AssertionError, not the game's exception."""
    from gaframe_broken.game import NibbleAnswers, NibbleCode, SupportsBatchRaises

    from gaframe.testing import check_environment

    with pytest.raises(AssertionError, match=r"^SupportsBatchRaises: raised ZeroDivisionError: division by zero "
                                             r"in supports_batch \(at game\.py:\d+\)$"):
        check_environment(SupportsBatchRaises(), NibbleCode(), NibbleAnswers())


def test_a_sweep_that_meets_a_mistake_says_what_it_kept(gaframe, tmp_path):
    """Stopped at its first run: no sweep directory is left behind to refuse the next attempt. Stopped later:
    the finished runs stay, and the line says how to finish the sweep once the plugin is mended."""
    sweep = ("sweep", "--env", "nibble", "--seeds", "2", "--population", "10", "--generations", "2")
    out = tmp_path / "first"
    refused(gaframe(*sweep, "--vary", "fitness=zero-over-zero", "--out", out),
            who("fitness", "zero-over-zero"), "nan", "no sweep directory was kept")
    assert not out.exists()
    out = tmp_path / "later"
    line = refused(gaframe(*sweep, "--vary", "fitness=nibble-score|zero-over-zero", "--out", out),
                   who("fitness", "zero-over-zero"), "finish it with the same command and --resume")
    assert str(out) in line and "no sweep directory was kept" not in line
    assert sorted(p.name for p in (out / "fitness=nibble-score").iterdir()) == ["seed-0", "seed-1"]
    assert all((out / "fitness=nibble-score" / s / "result.json").is_file() for s in ("seed-0", "seed-1"))


def test_a_scenario_option_need_not_be_a_string(gaframe, tmp_path):
    """scenario_option="length" for length: int = 8: each scenario gets the int it names (6, then 8)."""
    check_plugin("environment", "nibble-lengths")
    out = tmp_path / "run"
    code, _, err = gaframe("run", "--env", "nibble-lengths", "--set", "length=6,8", *SERIAL, "--out", out)
    assert code == 0, err
    result = json.loads((out / "result.json").read_text())
    assert len(result["scenario_fitness"]) == 2
    from gaframe import open_run

    played = open_run(out).elitist.play()
    assert [e.steps for e in played.episodes] == [6, 8]  # one episode of each length: the ints arrived


PACKAGED_GAME = """
import numpy as np


class Game:
    def reset(self, *, seed=None, options=None):
        return 0, {}

    def step(self, action):
        return self.choose(action), 0.0, True, False, {}

    def choose(self, action):
        return int(np.random.default_rng(0).integers(0, action))  # numpy refuses high <= 0: line 13
"""


def test_an_installed_plugins_line_is_named_not_numpys(tmp_path, monkeypatch):
    """A plugin in a venv's site-packages (inside the interpreter's lib folder) calls numpy, which raises
    in compiled code: the location is the plugin's own line, whatever the folder it is installed in."""
    import gaframe

    import sysconfig

    from gaframe.contract import checks as contract

    lib = tmp_path / "venv" / "lib" / "python3.11"  # a venv's platstdlib, as sysconfig gives it in a venv
    site = lib / "site-packages"
    (site / "packaged_game").mkdir(parents=True)
    (site / "packaged_game" / "__init__.py").write_text(PACKAGED_GAME)
    monkeypatch.syspath_prepend(str(site))
    paths = sysconfig.get_paths()
    monkeypatch.setattr(sysconfig, "get_paths", lambda *a, **k: {**paths, "platstdlib": str(lib)})
    monkeypatch.setattr(contract, "_MACHINERY", None)  # the folders are read again, with that platstdlib
    from packaged_game import Game

    class Code:
        n = 0

        def __call__(self, observation):
            return 0

    class Action:
        k = 1
        names = ("zero", "one")

        def decode(self, code):
            return int(code)

    with pytest.raises(gaframe.PluginError) as info:
        gaframe.rollout(Game(), Code(), [[0]], Action())
    assert str(info.value).endswith("raised ValueError: high <= 0 in step(0) (at __init__.py:13)")
    sys.modules.pop("packaged_game", None)
    monkeypatch.undo()
    contract._MACHINERY = None


def test_a_render_that_raises_is_one_line_and_writes_no_animation(gaframe, tmp_path):
    run = tmp_path / "run"
    assert gaframe("run", "--env", "renders-badly", *SERIAL, "--out", run).code == 0
    refused(gaframe("replay", run), who("environment", "renders-badly"), "raised RuntimeError: no canvas in render()")
    assert not (run / "replay.gif").exists()


@pytest.mark.parametrize("env", ["qualified-default", "draws-with-envs"])
def test_a_correct_spec_the_new_checks_might_misread_runs(gaframe, tmp_path, env):
    """A default named with its distribution, and a draw that needs envs: runs, as they did before the checks."""
    code, _out, err = gaframe("run", "--env", env, *SERIAL, "--out", tmp_path / "run")
    assert code == 0 and err == "", err


def test_the_game_the_mistakes_are_made_on_runs(gaframe, tmp_path):
    code, _out, err = gaframe("run", "--env", "nibble", *SERIAL, "--out", tmp_path / "run")
    assert code == 0 and err == ""
    assert (tmp_path / "run" / "result.json").is_file()
    elitist = json.loads((tmp_path / "run" / "elitist.json").read_text())
    assert {entry["series"] for entry in elitist["table"].values()} <= {"zero", "one", "two", "three"}
