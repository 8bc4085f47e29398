"""Shared fixtures: real plugin distributions installed with pip, and the CLI in-process."""

from __future__ import annotations

import importlib
import os
import subprocess
import sys
from pathlib import Path

import pytest

from gaframe.testing import invoke
from gaframe.runtime.registry import get_registry

HERE = Path(__file__).parent
TEST_PLUGINS = HERE / "plugins"


def pip(*args: str) -> None:
    subprocess.run([sys.executable, "-m", "pip", "--quiet", *args], check=True,
                   capture_output=True, text=True)


@pytest.fixture(scope="session")
def site(tmp_path_factory):
    """Where the test distributions are installed: a folder of this session's, not the venv.

    Each distribution is pip-installed (a real wheel, with its entry points) into a
    folder of its own; putting that folder on ``sys.path`` (and ``PYTHONPATH``, for
    the console script and worker processes) installs it, taking it off uninstalls
    it. So the tests never change the venv, and two test sessions can run at once.
    """
    return tmp_path_factory.mktemp("site")


_installed: dict[str, str] = {}


def install(site_root: Path, name: str) -> None:
    target = site_root / name
    if not target.exists():
        pip("install", "--no-deps", "--no-build-isolation", "--target", str(target), str(TEST_PLUGINS / name))
    _installed[name] = str(target)
    sys.path.insert(0, str(target))
    _sync()


def uninstall(name: str) -> None:
    target = _installed.pop(name, None)
    if target in sys.path:
        sys.path.remove(target)
    package = name.replace("-", "_")
    for module in [m for m in sys.modules if m == package or m.startswith(package + ".")]:
        del sys.modules[module]
    _sync()


def _sync() -> None:
    os.environ["PYTHONPATH"] = os.pathsep.join([*_installed.values(), *_base_pythonpath])
    importlib.invalidate_caches()
    get_registry(refresh=True)


_base_pythonpath = [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]


@pytest.fixture(scope="session")
def echo_plugin(site):
    """The third-party distribution tests/plugins/gaframe-echo, installed as a user would."""
    install(site, "gaframe-echo")
    yield "echo"
    uninstall("gaframe-echo")


@pytest.fixture
def troubles_plugin(site):
    with pytest.warns(UserWarning, match=r"gaframe-troubles:broken \(gaframe-troubles 0.0.1\): cannot load"):
        install(site, "gaframe-troubles")
    yield
    uninstall("gaframe-troubles")


@pytest.fixture
def gaframe():
    """Call the `gaframe` command in this process: gaframe("run", "--env", "echo")."""
    return invoke


@pytest.fixture(scope="module")
def broken_plugin(site):
    """tests/plugins/gaframe-broken: one component per way of breaking the 0.2 contract.

    Loading it warns: two of its modules define hooks gaframe never calls (a misspelled
    name, a missing ``@gaframe.hookimpl``). Installed for one test module at a time, not
    the session: its load problems would make every strict-mode load fail, and its names
    would change what `gaframe plugins` lists for the other tests (the site folder keeps
    the built distribution, so installing it again is only a sys.path entry).
    """
    with pytest.warns(UserWarning, match=r"gaframe-broken 0\.0\.1"):
        install(site, "gaframe-broken")
    yield "gaframe-broken"
    uninstall("gaframe-broken")


@pytest.fixture(scope="module")
def classic_plugin(site):
    """tests/plugins/gaframe-classic: a plugin written as gaframe 0.1 documented one.

    Loading it does not warn (its deprecations are said when its components are used);
    the fixture gives the folder it is installed in, for a fresh ``gaframe`` process.
    Installed for one test module at a time, as ``broken_plugin``: its names would change
    what `gaframe plugins` lists for the other tests.
    """
    install(site, "gaframe-classic")
    yield site / "gaframe-classic"
    uninstall("gaframe-classic")
