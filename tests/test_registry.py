import os
import subprocess
import sys
import tomllib

import pytest

from gaframe import GaframeError
from gaframe.registry import get_registry


def test_unknown_name_suggests_the_closest_and_lists_the_rest():
    with pytest.raises(GaframeError) as info:
        get_registry().spec("selection", "tournamnet")
    message = str(info.value)
    assert "Did you mean 'tournament'?" in message
    assert "roulette" in message and "truncation" in message


def test_import_gaframe_imports_no_plugin():
    code = "import gaframe, sys; print(sorted(m for m in sys.modules if m.startswith('gaframe_')))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_listing_plugins_imports_no_component_module():
    code = (
        "import sys; from importlib import metadata; from gaframe.registry import get_registry;"
        "r = get_registry(); [r.entries(k) for k in ('environment', 'selection', 'engine')];"
        "registered = {ep.value.split(':')[0] for ep in metadata.entry_points(group='gaframe')};"
        "print(sorted(m for m in sys.modules if m.startswith('gaframe_') and m not in registered and '.' in m))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_a_broken_plugin_is_named_and_the_others_keep_working(troubles_plugin, gaframe):
    result = gaframe("plugins")
    assert result.code == 0
    assert "failed to load:" in result.out
    assert "gaframe-troubles 0.0.1: cannot load 'gaframe_troubles.broken'" in result.out
    assert "ModuleNotFoundError" in result.out
    assert "roulette" in result.out  # gaframe-selection still works


def test_an_entry_point_that_registers_nothing_is_named(troubles_plugin, gaframe):
    """An entry point at a module without hooks, or in a group gaframe does not read, is listed, not silent."""
    out = gaframe("plugins").out
    assert ("gaframe-troubles 0.0.1: gaframe_troubles defines no gaframe hook (gaframe_environments, "
            "gaframe_perceptions, ...), so it registers nothing") in out
    assert ("gaframe-troubles 0.0.1: its entry point is in the group 'gaframe_plugins', which gaframe does not "
            "read: declare it under [project.entry-points.gaframe]") in out


def test_a_name_registered_twice_asks_the_user_to_choose(echo_plugin, troubles_plugin, gaframe, tmp_path):
    result = gaframe("run", "--env", "echo", "--selection", "tournament", "--out", tmp_path / "never")
    assert result.code == 2 and not (tmp_path / "never").exists()
    assert "gaframe-selection 0.1.0" in result.err and "gaframe-troubles 0.0.1" in result.err
    assert "choose one: gaframe-selection:tournament or gaframe-troubles:tournament" in result.err
    assert len(result.err.strip().splitlines()) == 1
    assert "clash: selection 'tournament'" in gaframe("plugins").out


def test_a_clash_does_not_break_default_runs_and_qualified_names_always_work(echo_plugin, troubles_plugin,
                                                                             gaframe, tmp_path):
    fast = ("--env", "echo", "--evaluator", "serial", "--population", "20", "--generations", "2", "--quiet")
    assert gaframe("run", *fast, "--seed", "1", "--out", tmp_path / "default").code == 0
    config = tomllib.loads((tmp_path / "default" / "config.toml").read_text())
    assert config["selection"] == "gaframe-selection:tournament"  # the default names its distribution
    for qualified in ("gaframe-selection:tournament", "gaframe-troubles:tournament"):
        out = tmp_path / qualified.split(":")[0]
        result = gaframe("run", *fast, "--seed", "1", "--selection", qualified, "--out", out)
        assert result.code == 0, result.err
    a, b = ((tmp_path / d / "history.csv").read_text().splitlines() for d in ("default", "gaframe-selection"))
    assert [r.rsplit(",", 1)[0] for r in a] == [r.rsplit(",", 1)[0] for r in b]


def test_a_qualified_name_from_the_wrong_distribution_says_who_has_it(gaframe, tmp_path):
    result = gaframe("run", "--env", "maze", "--selection", "gaframe-ga:tournament", "--out", tmp_path / "x")
    assert result.code == 2
    assert "selection 'tournament' is not provided by 'gaframe-ga'; it is provided by gaframe-selection" in result.err


def test_strict_mode_reraises_a_broken_plugin(troubles_plugin):
    code = "from gaframe.registry import get_registry; get_registry()"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env={"GAFRAME_STRICT_PLUGINS": "1", "PATH": "", "PYTHONPATH": os.environ["PYTHONPATH"]})
    assert out.returncode != 0
    assert "gaframe_dependency_that_is_not_installed" in out.stderr
