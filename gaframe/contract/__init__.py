"""The contract: what a plugin sees. It imports nothing else from gaframe.

- ``hookspecs``: every hook gaframe calls; ``specs``: the frozen dataclasses the hooks yield;
- ``protocols``: what each factory returns (Environment, Perception, ..., Engine, Evaluator);
- ``table``: the table layout (n, k, m); ``episodes``: what a fitness reads;
- ``observed``: what observers receive (a generation's row, the result, a read-only run);
- ``checks``: the checks on every value a plugin hands the kernel, shared by a run and the kit;
- ``errors``: a user's mistake, a plugin's, the deprecation warning; ``gamedata``: a game's data files.

Plugins import these names from ``gaframe`` itself, not from here.
"""

import importlib
import sys
import warnings
from typing import Any


def __getattr__(name: str) -> Any:
    """0.2's ``gaframe.contract`` module was the checks: its names still resolve, with a warning."""
    if name.startswith("__") or name in ("checks", "episodes", "errors", "gamedata", "hookspecs", "observed",
                                         "protocols", "specs", "table"):
        raise AttributeError(name)
    checks = importlib.import_module("gaframe.contract.checks")
    if not hasattr(checks, name):
        raise AttributeError(f"module 'gaframe.contract' has no attribute {name!r}")
    from gaframe.contract.errors import GaframeDeprecationWarning

    public = name in getattr(sys.modules.get("gaframe"), "__all__", ())  # the package, imported before this one
    where = f"from gaframe import {name}" if public else f"from gaframe.contract.checks import {name}"
    warnings.warn(f"gaframe.contract.{name} is deprecated since gaframe 0.3 and goes in 0.4: {where}",
                  GaframeDeprecationWarning, stacklevel=2)
    return getattr(checks, name)
