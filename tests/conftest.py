"""Shared fixtures: real plugin distributions installed with pip, and the CLI in-process."""

from __future__ import annotations

import importlib
import subprocess
import sys
from pathlib import Path

import pytest

from gaframe.testing import invoke
from gaframe.registry import get_registry

HERE = Path(__file__).parent
TEST_PLUGINS = HERE / "plugins"


def pip(*args: str) -> None:
    subprocess.run([sys.executable, "-m", "pip", "--quiet", *args], check=True,
                   capture_output=True, text=True)


def install(name: str) -> None:
    pip("install", "--no-deps", "--no-build-isolation", str(TEST_PLUGINS / name))
    importlib.invalidate_caches()
    get_registry(refresh=True)


def uninstall(name: str) -> None:
    pip("uninstall", "--yes", name)
    importlib.invalidate_caches()
    get_registry(refresh=True)


@pytest.fixture(scope="session", autouse=True)
def _no_leftover_troubles():
    """A crashed earlier session may have left the clashing plugin installed."""
    pip("uninstall", "--yes", "gaframe-troubles")
    get_registry(refresh=True)


@pytest.fixture(scope="session")
def echo_plugin():
    """The third-party distribution tests/plugins/gaframe-echo, installed as a user would."""
    install("gaframe-echo")
    yield "echo"
    uninstall("gaframe-echo")


@pytest.fixture
def troubles_plugin():
    with pytest.warns(UserWarning, match=r"gaframe-troubles:broken \(gaframe-troubles 0.0.1\) failed"):
        install("gaframe-troubles")
    yield
    uninstall("gaframe-troubles")


@pytest.fixture
def gaframe():
    """Call the `gaframe` command in this process: gaframe("run", "--env", "echo")."""
    return invoke
