"""0.2's module paths keep working for one release, each with a GaframeDeprecationWarning that names
the new place: a script or plugin written against 0.2's docs runs unchanged on 0.3."""

from __future__ import annotations

import subprocess
import sys
import warnings

import pytest

import gaframe
from gaframe import GaframeDeprecationWarning
from gaframe._moved import MOVED

#: old path -> a name it had, and the object that name is now
SAMPLES = [
    ("gaframe.run", "Run", "gaframe.runtime.run"),
    ("gaframe.run", "GenerationStats", "gaframe.contract.observed"),
    ("gaframe.run", "validation_seed", "gaframe.runtime.seeds"),
    ("gaframe.run", "FitnessCache", "gaframe.runtime.cache"),
    ("gaframe.run", "check_pairing", "gaframe.runtime.compose"),
    ("gaframe.run", "CHECKPOINT_SECONDS", "gaframe.runtime.recorder"),
    ("gaframe.config", "RunConfig", "gaframe.runtime.config"),
    ("gaframe.registry", "get_registry", "gaframe.runtime.registry"),
    ("gaframe.store", "RunDirectory", "gaframe.runtime.directory"),
    ("gaframe.evaluation", "Problem", "gaframe.runtime.problem"),
    ("gaframe.evaluation", "SerialEvaluator", "gaframe.runtime.evaluators"),
    ("gaframe.rollout", "Episodes", "gaframe.contract.episodes"),
    ("gaframe.rollout", "rollout", "gaframe.runtime.rollout"),
    ("gaframe.explain", "explain", "gaframe.tools.explain"),
    ("gaframe.slim", "load", "gaframe.tools.slim"),
    ("gaframe.sweep", "wilson", "gaframe.tools.sweep"),
    ("gaframe.gamedata", "read_data_file", "gaframe.contract.gamedata"),
    ("gaframe.contract", "Checked", "gaframe.contract.checks"),
    ("gaframe.errors", "PluginError", "gaframe.contract.errors"),
]


@pytest.mark.parametrize("old, name, home", SAMPLES)
def test_an_old_import_path_works_and_says_where_the_name_went(old, name, home):
    import importlib

    module = importlib.import_module(old)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        value = getattr(module, name)
    assert value is getattr(importlib.import_module(home), name)
    said = [str(w.message) for w in caught if issubclass(w.category, GaframeDeprecationWarning)]
    assert len(said) == 1 and f"{old}.{name} is deprecated since gaframe 0.3" in said[0]
    # a name the package exports is pointed at the package, any other at its new module
    where = f"from gaframe import {name}" if name in gaframe.__all__ else f"from {home} import {name}"
    assert said[0].endswith(where)


def test_the_warning_points_at_the_line_that_imports(tmp_path):
    script = tmp_path / "old_script.py"
    script.write_text("import warnings\nwarnings.simplefilter('always')\nfrom gaframe.run import Run\n")
    done = subprocess.run([sys.executable, str(script)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert "old_script.py:3: GaframeDeprecationWarning: gaframe.run.Run is deprecated" in done.stderr


def test_an_old_module_without_the_name_says_so():
    import gaframe.run as old

    with pytest.raises(AttributeError, match="module 'gaframe.run' has no attribute 'nothing_here'"):
        old.nothing_here  # noqa: B018


def test_every_old_module_resolves():
    import importlib

    for old, (home, elsewhere) in MOVED.items():
        module = importlib.import_module(old)
        for name, where in elsewhere.items():
            assert hasattr(importlib.import_module(where), name), f"{old}.{name} -> {where}"
        assert module.__doc__.startswith("Deprecated since gaframe 0.3")
        importlib.import_module(home)


def test_an_old_module_never_replaces_a_name_the_package_exports():
    # gaframe.rollout is a function of the package and was a module in 0.2: importing the old module
    # (here, or in any plugin) must leave the function where plugins call it
    import importlib

    function = gaframe.rollout
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        old = importlib.import_module("gaframe.rollout")
        from gaframe.rollout import Episodes  # noqa: F401
    assert gaframe.rollout is function and callable(gaframe.rollout)
    assert old is not function
