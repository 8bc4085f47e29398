"""Output paths a run or a picture cannot be written to: one line, exit 2, nothing half-written.

The full disk is real: the run's process gets a file size limit (RLIMIT_FSIZE), so its
writes fail with EFBIG exactly where a full disk fails them with ENOSPC.
"""

import os
import resource
import subprocess
import sys
from pathlib import Path

import pytest

GAFRAME = str(Path(sys.executable).with_name("gaframe"))
FAST = ("--env", "echo", "--evaluator", "serial", "--population", "8", "--generations", "3", "--seed", "1",
        "--quiet")
pytestmark = pytest.mark.usefixtures("echo_plugin")


def one_line(result, *expected):
    code, _out, err = result
    assert code == 2, err
    assert "Traceback" not in err and err.count("\n") == 1 and err.startswith("error: "), err
    for text in expected:
        assert text in err, f"{text!r} not in {err!r}"
    return err


def read_only_place(tmp_path):
    if os.geteuid() == 0:  # root writes anywhere it has permission bits for: sysfs is read-only for root too
        return Path("/sys/gaframe-test")
    folder = tmp_path / "locked"
    folder.mkdir()
    folder.chmod(0o500)
    return folder / "run"


@pytest.mark.parametrize("make, expected", [
    (lambda t: t / ("x" * 300), "a name in it is 300 bytes long; at most 230 are allowed"),
    (lambda t: (t / "file").write_text("") or t / "file" / "run", "file' is a file, not a folder"),
    (lambda t: os.symlink(t / "loop", t / "loop") or t / "loop" / "run",
     "is a symbolic link that leads nowhere or in a loop"),
    (read_only_place, "cannot create run directory"),
], ids=["name-too-long", "parent-is-a-file", "symlink-loop", "read-only"])
def test_a_run_directory_that_cannot_be_made_is_one_line(gaframe, tmp_path, make, expected):
    out = make(tmp_path)
    before = sorted(p.name for p in tmp_path.iterdir())
    one_line(gaframe("run", *FAST, "--out", out), expected)
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # nothing made, no temporary left


def test_missing_parents_of_a_run_directory_are_made(gaframe, tmp_path):
    out = tmp_path / "a" / "b" / "run"
    assert gaframe("run", *FAST, "--out", out).code == 0
    assert (out / "result.json").exists()
    assert [p.name for p in (tmp_path / "a" / "b").iterdir()] == ["run"]  # no temporary folder beside it


@pytest.fixture
def finished(gaframe, tmp_path):
    out = tmp_path / "run"
    assert gaframe("run", *FAST, "--out", out).code == 0
    return out


@pytest.mark.parametrize("command", ["plot", "eval"])
def test_a_picture_is_never_written_over_a_file_or_to_a_bad_place(gaframe, tmp_path, finished, command):
    option = "--out" if command == "plot" else "--png"
    (tmp_path / "mine.png").write_bytes(b"precious")
    for target, expected in [
        (tmp_path / "mine", "must end in .png"),  # matplotlib would have written mine.png over it
        (tmp_path / "mine.png", "already exists"),
        (tmp_path / "nowhere" / "x.png", "nowhere' does not exist"),
        (finished / "config.toml" / "x.png", "is not a folder"),
    ]:
        one_line(gaframe(command, finished, option, target), expected)
    assert (tmp_path / "mine.png").read_bytes() == b"precious"


def limited(size):
    def limit():
        resource.setrlimit(resource.RLIMIT_FSIZE, (size, size))
    return limit


def test_a_full_disk_before_the_first_checkpoint_leaves_nothing(tmp_path):
    out = tmp_path / "run"
    done = subprocess.run([GAFRAME, "run", *FAST, "--out", str(out)], capture_output=True, text=True,
                          preexec_fn=limited(2000))
    one_line((done.returncode, done.stdout, done.stderr), "cannot write", "checkpoint.npz",
             "File too large", "no run directory was kept")
    assert not out.exists()


VEHICLE = ("--env", "vehicle", "--population", "10", "--generations", "2", "--seed", "1", "--evaluator", "serial",
           "--quiet")


def test_a_full_disk_at_the_final_writes_keeps_the_checkpoint_and_resume_finishes(tmp_path):
    whole = tmp_path / "whole"
    assert subprocess.run([GAFRAME, "run", *VEHICLE, "--out", str(whole)], capture_output=True).returncode == 0
    sizes = {p.name: p.stat().st_size for p in whole.iterdir()}
    limit = max(sizes["checkpoint.npz"], sizes["history.csv"], sizes["config.toml"]) + 64
    assert sizes["trajectory.png"] > limit, sizes  # the picture is what the full disk refuses
    out = tmp_path / "full"
    done = subprocess.run([GAFRAME, "run", *VEHICLE, "--out", str(out)], capture_output=True, text=True,
                          preexec_fn=limited(limit))
    one_line((done.returncode, done.stdout, done.stderr), "cannot write", "trajectory.png", "File too large",
             "is intact", f"gaframe resume {out}")
    assert not (out / "result.json").exists()
    assert not [p for p in out.iterdir() if "gaframe-tmp" in p.name]  # no half-written temporary
    resumed = subprocess.run([GAFRAME, "resume", str(out), "--quiet"], capture_output=True, text=True)
    assert resumed.returncode == 0, resumed.stderr
    assert (out / "elitist.json").read_text() == (whole / "elitist.json").read_text()
    assert (out / "trajectory.png").read_bytes() == (whole / "trajectory.png").read_bytes()
