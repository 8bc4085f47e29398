"""What keeps `gaframe` quick end to end: a light `--help`, a checkpoint at most once a second."""

import json
import subprocess
import sys
import time

import numpy as np
import pytest

HEAVY = ("matplotlib", "PIL", "numba", "pymunk", "gymnasium", "minigrid", "pygame", "scipy")
KERNEL_HEAVY = ("gaframe.run", "gaframe.evaluation", "gaframe.rollout_batch")


@pytest.mark.parametrize("args", [["--help"], ["plugins"], ["run", "--help"]])
def test_help_and_plugins_import_no_game_and_no_plotting_library(args):
    """A plugin's registration module (``gaframe_vehicle.plugin``) is imported to list it; its game,
    numba, pymunk and the plotting libraries are not."""
    code = ("import sys; from gaframe.cli import main; sys.argv = ['gaframe', *sys.argv[1:]]\n"
            "try:\n    main()\nexcept SystemExit:\n    pass\n"
            "print('MODULES', ' '.join(sorted(sys.modules)), file=sys.stderr)")
    done = subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    modules = [x for x in done.stderr.splitlines() if x.startswith("MODULES")][-1].split()[1:]
    assert "gaframe_vehicle.plugin" in modules or args != ["plugins"]  # the plugins were listed
    heavy = [m for m in modules if m.split(".")[0] in HEAVY or m in KERNEL_HEAVY
             or (m.startswith("gaframe_") and "." in m and m.split(".")[1] != "plugin")]
    assert heavy == [], f"gaframe {' '.join(args)} imported {heavy}"


def test_the_checkpoint_is_written_at_most_once_a_second_and_at_the_stop(echo_plugin, tmp_path):
    from gaframe.runtime.config import RunConfig
    from gaframe.runtime.directory import RunDirectory
    from gaframe.runtime.recorder import CHECKPOINT_SECONDS
    from gaframe.runtime.run import Run

    out = tmp_path / "run"
    seen = []  # (seconds into the run, the generation in checkpoint.npz on disk)

    def look(stats):
        path = out / "checkpoint.npz"
        on_disk = RunDirectory.open(out).read_checkpoint()[1]["engine"]["generation"] if path.exists() else None
        seen.append((time.monotonic(), stats.generation, on_disk))

    config = RunConfig(env="echo", evaluator="serial", population=2, generations=400, seed=2, target=1.0,
                       mutation_rate=0.5,  # each child is a random table: none solves in 400 generations
                       options={"env": {"fixed": True, "length": 64}})
    run = Run(config, out=out, on_generation=look)
    start = time.monotonic()
    result = run.execute()
    elapsed = time.monotonic() - start
    written = {g for _, _, g in seen if g is not None}
    assert len(seen) == result.generations > 20  # enough generations that most are not written
    assert len(written) <= elapsed / CHECKPOINT_SECONDS + 1
    assert any(g is None or g < generation for _, generation, g in seen)  # some generations were not written
    _, meta = RunDirectory.open(out).read_checkpoint()
    assert meta["engine"]["generation"] == result.generations  # the stop wrote the last one
    history = (out / "history.csv").read_text().splitlines()
    assert len(history) - 1 == result.generations


def test_a_run_cut_between_checkpoints_resumes_exactly(echo_plugin, tmp_path):
    """The state of an unwritten generation is written on the way out of an error: a resume from it
    plays exactly the rest of the uncut run."""
    from gaframe.runtime.config import RunConfig
    from gaframe.runtime.run import Run

    config = RunConfig(env="echo", evaluator="serial", population=30, generations=30, seed=5, target=1.0,
                       options={"env": {"fixed": True, "length": 64}})
    whole = Run(config, out=tmp_path / "whole")
    whole.execute()

    class Cut(Exception):
        pass

    def cut(stats):
        if stats.generation == 7:
            raise Cut()

    with pytest.raises(Cut):
        Run(config, out=tmp_path / "cut", on_generation=cut).execute()
    resumed = Run.resume(tmp_path / "cut")
    assert resumed.engine.generation == 7  # written on the way out, although less than a second had passed
    resumed.execute()
    for name in ("elitist.json", "history.csv"):
        a, b = ((p / name).read_text() for p in (tmp_path / "whole", tmp_path / "cut"))
        if name == "history.csv":  # seconds differ
            a, b = ([row.split(",")[:5] for row in x.splitlines()] for x in (a, b))
        assert a == b, name
    assert json.loads((tmp_path / "cut" / "result.json").read_text())["evaluations"] == whole.result.evaluations
    assert np.array_equal(resumed.best_genome, whole.best_genome)


def test_a_kill_during_the_final_writes_leaves_a_resume_that_rewrites_history(echo_plugin, tmp_path):
    """The last checkpoint is written while the elitist is replayed and drawn: a SIGKILL there can leave
    the checkpoint of the last generation with an older history.csv and no result.json. The resume
    plays nothing and writes history.csv from the checkpoint with the final files."""
    from gaframe.runtime.config import RunConfig
    from gaframe.runtime.run import Run

    config = RunConfig(env="echo", evaluator="serial", population=2, generations=12, seed=3, target=1.0,
                       mutation_rate=0.5, options={"env": {"fixed": True}})
    out = tmp_path / "run"
    Run(config, out=out).execute()
    whole = {name: (out / name).read_text() for name in ("history.csv", "elitist.json")}
    (out / "history.csv").write_text("\n".join(whole["history.csv"].splitlines()[:4]) + "\n")  # an older one
    (out / "result.json").unlink()
    Run.resume(out).execute()
    assert (out / "history.csv").read_text() == whole["history.csv"]
    assert (out / "elitist.json").read_text() == whole["elitist.json"]


def test_the_command_line_process_skips_the_last_garbage_collections_an_in_process_call_does_not():
    """``gaframe`` (``main()`` with no arguments, as the console script calls it) freezes the live objects
    as it ends, so the interpreter's shutdown does not collect numba's and LLVM's objects one by one
    (about 0.25 s after a vehicle run: ``benchmarks/cold_start.py``); ``main([...])`` called from a
    program that goes on (a test, a notebook) leaves the collector as it was."""
    code = ("import atexit, gc, sys; from gaframe.cli import main\n"
            "atexit.register(lambda: print('FROZEN', gc.get_freeze_count(), file=sys.stderr))\n"
            "if sys.argv[1] == 'argv':\n"
            "    try:\n"
            "        main(['plugins'])\n"
            "    except SystemExit:\n"
            "        pass\n"
            "    print('AFTER', gc.get_freeze_count(), gc.isenabled(), file=sys.stderr)\n"
            "else:\n"
            "    sys.argv = ['gaframe', 'plugins']\n"
            "    main()\n")
    for how, frozen in (("argv", False), ("console", True)):
        done = subprocess.run([sys.executable, "-c", code, how], capture_output=True, text=True, timeout=120)
        assert done.returncode == 0, done.stderr
        assert "vehicle" in done.stdout  # the command did its work
        count = int([x for x in done.stderr.splitlines() if x.startswith("FROZEN")][-1].split()[1])
        assert (count > 0) is frozen, (how, count)
        if how == "argv":
            assert [x for x in done.stderr.splitlines() if x.startswith("AFTER")] == ["AFTER 0 True"]


def test_the_progress_line_is_redrawn_at_most_ten_times_a_second_and_ends_on_the_last_generation():
    """A fast run's progress line: not one terminal write a generation, and the line left on the
    screen is the last generation's."""
    import io

    from gaframe.cli import Progress
    from gaframe.contract.observed import GenerationStats

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    screen = Terminal()
    progress = Progress(screen)
    start = time.monotonic()
    for g in range(1, 2001):
        progress(GenerationStats(generation=g, best=g / 2000, mean=0.1, std=0.0, evaluations=100 * g,
                                 seconds=time.monotonic() - start + 1e-3, generations=2000))
    progress.close()
    elapsed = time.monotonic() - start
    drawn = screen.getvalue().split("\r")[1:]
    assert 1 <= len(drawn) <= elapsed / 0.1 + 2  # one now and then, and the last one
    assert drawn[-1].startswith("gen 2000/2000  best 1.0000") and drawn[-1].endswith("\n")
    quiet = Terminal()
    quiet.isatty = lambda: False  # not a terminal: nothing at all
    silent = Progress(quiet)
    silent(GenerationStats(1, 0.5, 0.1, 0.0, 100, 0.01, 10))
    silent.close()
    assert quiet.getvalue() == ""
