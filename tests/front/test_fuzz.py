"""The CLI driven in-process with random subcommands, options and values (hypothesis, 2,000 examples).

Whatever a user types: no traceback, an exit status of 0, 1 or 2, no run directory left by a
failed run, and the finished run every command may read is never changed by one that only
reads it. The values are drawn from what users get wrong: empty strings, NaN, negative and
huge numbers, names too long, unicode, paths to nothing, to a file, to a damaged run.
"""

import os
import shutil
from collections import Counter

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gaframe.testing import invoke

pytestmark = pytest.mark.usefixtures("echo_plugin")
TALLY: Counter = Counter()  # (command, exit status) over the examples, for the check below

NASTY = ["", " ", "nan", "inf", "-inf", "-1", "0", "1", "1e309", "0.5", "x", "é", "a=b", "=", "a,b", "|",
         "9" * 30, "x" * 300, "\x00", "--", "-", "true"]
SMALL_INTS = ["1", "2", "3", "4", "0", "-1", "nan", "x"]
ENVS = ["echo", "echo", "echo", "gaframe-echo:echo", "nope", "", "maze", "echo,echo"]


@pytest.fixture(scope="module")
def place(tmp_path_factory):
    """A finished echo run, a damaged copy of it, a file, and an empty folder to write into."""
    root = tmp_path_factory.mktemp("fuzz")
    done = root / "done"
    result = invoke("run", "--env", "echo", "--population", "6", "--generations", "2", "--seed", "1",
                    "--evaluator", "serial", "--quiet", "--out", done)
    assert result.code == 0, result.err
    damaged = root / "damaged"
    shutil.copytree(done, damaged)
    (damaged / "checkpoint.npz").write_bytes(b"PK\x03\x04 garbled")
    (damaged / "result.json").write_text("{", encoding="utf-8")
    (root / "file.txt").write_text("not a run\n", encoding="utf-8")
    (root / "out").mkdir()
    return root


def paths(root):
    """Paths a user might pass: the runs, a file, a missing one, new ones of every kind."""
    return st.sampled_from([
        str(root / "done"), str(root / "damaged"), str(root / "file.txt"), str(root / "missing"),
        str(root / "out" / "new"), str(root / "out" / "new.png"), str(root / "out" / "new.gif"),
        str(root / "out" / "new.json"), str(root / "file.txt" / "under"), str(root / "out" / ("y" * 300)),
        "", "/sys/gaframe-fuzz",
    ])


def values(root):
    return st.one_of(st.sampled_from(NASTY), paths(root), st.text(max_size=12))


#: Values a user means well with, per option: half of the values drawn come from here.
GOOD = {
    "--selection": ["tournament", "gaframe-selection:roulette"], "--crossover": ["uniform", "one-point"],
    "--mutation": ["bitflip"], "--evaluator": ["serial"], "--crossover-rate": ["0.5", "1"],
    "--mutation-rate": ["0.1", "0"], "--elitism": ["0", "2"], "--target": ["0.5", "1"], "--seed": ["0", "7"],
    "--rollout": ["auto", "reference"], "--max-steps": ["1000"], "--episode-seconds": ["5", "0"],
    "--set": ["selection.size=2", "length=4", "size=3"], "--format": ["text", "json", "csv", "markdown"],
    "--default": ["most-frequent"], "--alternatives": ["auto", "positions"], "--kind": ["selection", "game"],
    "--vary": ["elitism=0|1", "population=4|6"], "--engine": ["generational"],
}


def options(root, names, small=()):
    """A list of ``--name value`` pairs: any names of the command, in any order, each maybe repeated."""
    def pair(name):
        if name in small:
            value = st.sampled_from(SMALL_INTS)
        elif name in GOOD:
            value = st.one_of(st.sampled_from(GOOD[name]), values(root))
        else:
            value = values(root)
        return st.tuples(st.just(name), value)

    return st.lists(st.sampled_from(names).flatmap(pair), max_size=3)


def command(root):
    run_opts = ["--env", "--engine", "--selection", "--crossover", "--mutation", "--evaluator", "--perception",
                "--codec", "--fitness", "--population", "--generations", "--crossover-rate", "--mutation-rate",
                "--elitism", "--series-length", "--target", "--seed", "--episodes", "--validation", "--rollout",
                "--max-steps", "--episode-seconds", "--set", "--config", "--from", "--rounds"]
    small = {"--population", "--generations", "--series-length", "--episodes", "--validation", "--rounds"}
    run = st.tuples(st.just("run"), st.sampled_from(ENVS), options(root, run_opts, small), paths(root))
    run_dir = st.one_of(st.just(str(root / "done")), paths(root))  # half the time the run that is there
    resume = st.tuples(st.just("resume"), run_dir, options(root, ["--generations"], {"--generations"}),
                       st.just(None))
    reading = st.tuples(st.sampled_from(["show", "eval", "plot", "explain", "slim", "replay"]), run_dir,
                        options(root, ["--set", "--png", "--out", "--format", "--fps", "--stride", "--default",
                                       "--controller", "--env", "--filmstrip", "--alternatives"],
                                {"--fps", "--stride"}), st.just(None))
    sweep = st.tuples(st.just("sweep"), st.sampled_from(ENVS),
                      options(root, ["--seeds", "--vary", "--set", "--jobs", "--generations", "--population"],
                              {"--seeds", "--jobs", "--generations", "--population"}), paths(root))
    other = st.tuples(st.sampled_from(["plugins", "new-plugin", "nope", "--version", "--help"]), values(root),
                      options(root, ["--kind", "--out"]), st.just(None))
    return st.one_of(run, resume, reading, sweep, other)


def flatten(name, first, pairs, out):
    args = [name]
    if name in ("run", "sweep"):
        args += ["--env", first]
        if name == "run":  # small and fast whatever else is drawn; drawn values come after and win
            args += ["--population", "4", "--generations", "1", "--evaluator", "serial", "--quiet"]
        else:
            args += ["--seeds", "1", "--generations", "1", "--population", "4"]
    elif first is not None:
        args.append(first)
    for key, value in pairs:
        args += [key, value]
    if out is not None:
        args += ["--out", out]
    return args


def snapshot(root):
    return {p.relative_to(root): p.read_bytes() for p in (root / "done").rglob("*") if p.is_file()}


@settings(max_examples=int(os.environ.get("GAFRAME_FUZZ_EXAMPLES", 2000)), deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow,
                                 HealthCheck.data_too_large])
@given(data=st.data())
def test_no_command_line_ends_in_a_traceback(place, data, monkeypatch):
    monkeypatch.chdir(place)  # what a command writes by default (new-plugin's ./gaframe-NAME) lands here
    name, first, pairs, out = data.draw(command(place))
    args = flatten(name, first, pairs, out)
    before = snapshot(place)
    existed = {*place.iterdir(), *(place / "out").iterdir()}
    result = invoke(*args)
    TALLY[(name, result.code)] += 1
    assert "Traceback" not in result.err and "Traceback" not in result.out, (args, result.err)
    assert result.code in (0, 1, 2), (args, result.code, result.err)
    if result.code != 0:
        assert result.err.strip().startswith("error: ") or result.err.strip().startswith("Usage") or \
            "warning: " in result.err, (args, result.err)
        new = {*place.iterdir(), *(place / "out").iterdir()} - existed
        assert not new, (args, new, result.err)  # a failed command leaves nothing behind
    after = snapshot(place)
    if name in ("show", "eval", "plot", "explain", "slim", "replay", "sweep", "run"):
        # the finished run is only read (plot and replay may add their pictures beside its files)
        assert {k: after.get(k) for k in before} == before, args
    for added in set(after) - set(before):
        (place / added).unlink()
    for path in {*place.iterdir(), *(place / "out").iterdir()} - existed:  # the next example starts clean
        shutil.rmtree(path) if path.is_dir() else path.unlink()


def test_the_fuzz_reached_every_command_and_both_outcomes():
    """Not a fuzz of the argument parser alone: every command ran, some succeeded, some were refused."""
    if not TALLY:
        pytest.skip("runs after test_no_command_line_ends_in_a_traceback")
    print("examples by command and exit status:", dict(sorted(TALLY.items())))
    names = {name for name, _ in TALLY}
    assert {"run", "resume", "show", "eval", "plot", "explain", "slim", "replay", "sweep", "plugins"} <= names, TALLY
    share = sum(TALLY.values()) / 2000  # the bounds are for the full 2,000 examples
    assert sum(n for (name, code), n in TALLY.items() if code == 0 and name == "run") >= 20 * share, TALLY
    assert sum(n for (name, code), n in TALLY.items() if code == 0 and name != "run") >= 100 * share, TALLY
    assert sum(n for (_, code), n in TALLY.items() if code == 2) >= 500 * share, TALLY
