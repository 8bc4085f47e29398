"""`gaframe new-plugin`: the folder it writes is a distribution that installs, passes its own tests and runs."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

from gaframe.tools.scaffold import KINDS
from gaframe.testing import invoke


def test_every_kind_installs_passes_its_own_tests_and_runs(tmp_path):
    folders = []
    for kind in KINDS:
        result = invoke("new-plugin", f"demo-{kind}", "--kind", kind, "--out", tmp_path / f"gaframe-demo-{kind}")
        assert result.code == 0, result.err
        folders.append(tmp_path / f"gaframe-demo-{kind}")
        assert {p.name for p in folders[-1].iterdir()} == {"pyproject.toml", "README.md", "tests",
                                                            f"gaframe_demo_{kind}"}
    site = tmp_path / "site"  # installed as a user would, with pip, but not into the venv
    subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--no-build-isolation",
                    "--target", str(site), *map(str, folders)], check=True, capture_output=True)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(site), os.environ.get("PYTHONPATH", "")])}
    tests = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "--import-mode=importlib",
                            *[str(f / "tests") for f in folders]], capture_output=True, text=True, env=env,
                           cwd=tmp_path)
    assert tests.returncode == 0, tests.stdout[-3000:]
    assert f"{2 * len(KINDS)} passed" in tests.stdout
    gaframe_exe = Path(sys.executable).with_name("gaframe")
    run = subprocess.run([str(gaframe_exe), "run", "--env", "demo-game", "--seed", "1", "--out", str(tmp_path / "r")],
                         capture_output=True, text=True, env=env)
    assert run.returncode == 0, run.stderr
    assert "best fitness" in run.stdout and (tmp_path / "r" / "result.json").exists()
    assert not (tmp_path / "r" / "trajectory.png").exists()  # the line game has no draw(): no picture
    listed = subprocess.run([str(gaframe_exe), "plugins"], capture_output=True, text=True, env=env).stdout
    for kind in KINDS:
        assert f"gaframe-demo-{kind} 0.1.0" in listed


@pytest.mark.parametrize("args, message", [
    (("Bad_Name",), "use 2-40 lowercase letters"),
    (("ok", "--kind", "engine"), "Invalid value for '--kind'"),
])
def test_a_bad_name_or_kind_is_one_line(tmp_path, args, message):
    result = invoke("new-plugin", *args, "--out", tmp_path / "x")
    assert result.code == 2 and message in result.err and len(result.err.strip().splitlines()) == 1
    assert not (tmp_path / "x").exists()


def test_an_existing_folder_is_never_touched(tmp_path):
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "notes.txt").write_text("keep me")
    result = invoke("new-plugin", "demo", "--out", tmp_path / "mine")
    assert result.code == 2 and "already exists" in result.err
    assert [p.name for p in (tmp_path / "mine").iterdir()] == ["notes.txt"]
