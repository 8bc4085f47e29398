import subprocess
import sys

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
        "import sys; from gaframe.registry import get_registry; r = get_registry();"
        "[r.entries(k) for k in ('environment', 'selection', 'engine')];"
        "print(sorted(m for m in sys.modules if m.startswith('gaframe_') and not m.endswith('.plugin')"
        " and '.' in m))"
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


def test_a_name_registered_twice_names_both_distributions(echo_plugin, troubles_plugin, gaframe):
    result = gaframe("run", "--env", "echo", "--selection", "tournament", "--out", "never")
    assert result.code == 2
    assert "gaframe-selection 0.1.0" in result.err and "gaframe-troubles 0.0.1" in result.err
    assert len(result.err.strip().splitlines()) == 1
    assert "clash: selection 'tournament'" in gaframe("plugins").out


def test_strict_mode_reraises_a_broken_plugin(troubles_plugin):
    code = "from gaframe.registry import get_registry; get_registry()"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env={"GAFRAME_STRICT_PLUGINS": "1", "PATH": ""})
    assert out.returncode != 0
    assert "gaframe_dependency_that_is_not_installed" in out.stderr
