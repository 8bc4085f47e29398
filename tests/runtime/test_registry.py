import os
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from gaframe import GaframeError
from gaframe.runtime.registry import get_registry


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



EXAMPLES = Path(__file__).parents[2] / "docs" / "examples"


@pytest.fixture
def corridor_module(monkeypatch):
    """docs/examples/corridor.py on sys.path (and PYTHONPATH, for workers): a plugin module, registered by name."""
    name = "corridor"
    monkeypatch.syspath_prepend(str(EXAMPLES))
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(EXAMPLES), os.environ.get("PYTHONPATH", "")]))
    before = os.environ.get("GAFRAME_PLUGINS")
    monkeypatch.delenv("GAFRAME_PLUGINS", raising=False)
    yield name
    sys.modules.pop(name, None)
    monkeypatch.undo()  # puts back a GAFRAME_PLUGINS the session had ...
    if before is None:
        os.environ.pop("GAFRAME_PLUGINS", None)  # ... or drops the one use_plugin set
    get_registry(refresh=True)


def test_a_plugin_module_without_a_distribution_runs_in_this_process_and_its_workers(corridor_module):
    """gaframe.use_plugin(name): the kernel's whole path (checks, kit, the processes evaluator) for a module
    that was never packaged; the workers register it from GAFRAME_PLUGINS, and give the serial run's result."""
    import gaframe
    from gaframe.testing import check_plugin

    gaframe.use_plugin(corridor_module)
    assert os.environ["GAFRAME_PLUGINS"] == corridor_module
    assert get_registry().label("environment", "corridor") == f"environment 'corridor' ({corridor_module} local)"
    check_plugin("environment", "corridor")
    runs = {evaluator: gaframe.evolve("corridor", seed=3, generations=4, population=20, evaluator=evaluator)
            for evaluator in ("serial", "processes")}
    assert runs["processes"].generations == 4  # all four generations evaluated by the workers (not solved early)
    assert [h["best"] for h in runs["serial"].history] == [h["best"] for h in runs["processes"].history]
    assert runs["serial"].elitist.bits.tolist() == runs["processes"].elitist.bits.tolist()


def test_use_plugin_refuses_what_it_cannot_register(corridor_module):
    import gaframe

    with pytest.raises(gaframe.GaframeError, match=r"^use_plugin: cannot import 'no_such_module_here': "
                                                   r"ModuleNotFoundError"):
        gaframe.use_plugin("no_such_module_here")
    with pytest.raises(gaframe.GaframeError, match="not __main__"):
        gaframe.use_plugin("__main__")
    assert "GAFRAME_PLUGINS" not in os.environ


def test_gaframe_plugins_names_a_module_it_cannot_import(gaframe, monkeypatch):
    monkeypatch.setenv("GAFRAME_PLUGINS", "no_such_module_here")
    get_registry(refresh=True)
    try:
        out = gaframe("plugins").out
    finally:
        monkeypatch.undo()
        get_registry(refresh=True)
    assert ("no_such_module_here local: cannot import 'no_such_module_here' (GAFRAME_PLUGINS): "
            "ModuleNotFoundError") in out


def test_a_module_both_installed_and_named_in_gaframe_plugins_is_registered_once(gaframe, monkeypatch):
    """Tried locally, then pip-installed with the variable still set: the entry point's registration stands."""
    monkeypatch.setenv("GAFRAME_PLUGINS", "gaframe_maze.plugin")
    get_registry(refresh=True)
    try:
        result = gaframe("plugins")
    finally:
        monkeypatch.undo()
        get_registry(refresh=True)
    assert result.code == 0, result.err
    assert "clash" not in result.out and "failed to load" not in result.out
    assert [line.split()[:2] for line in result.out.splitlines() if line.startswith("  maze ")] == [
        ["maze", "gaframe-maze"]]
