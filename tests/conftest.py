"""Shared fixtures: real plugin distributions installed with pip, and the CLI in-process."""

from __future__ import annotations

import importlib
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

from gaframe.cli import main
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
    install("gaframe-troubles")
    yield
    uninstall("gaframe-troubles")


@dataclass
class CliResult:
    code: int
    out: str
    err: str


@pytest.fixture
def gaframe(capsys):
    """Call the `gaframe` command in this process: gaframe("run", "--env", "echo")."""

    def call(*args: str) -> CliResult:
        capsys.readouterr()
        try:
            main([str(a) for a in args])
            code = 0
        except SystemExit as exc:
            code = int(exc.code or 0)
        captured = capsys.readouterr()
        return CliResult(code, captured.out, captured.err)

    return call
