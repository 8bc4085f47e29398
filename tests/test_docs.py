"""Meta-tests that keep the contract honest (after datasette's)."""

import inspect
import re
from pathlib import Path

from gaframe import hookspecs

ROOT = Path(__file__).parent.parent
HOOKS = {name: fn for name, fn in vars(hookspecs).items()
         if name.startswith("gaframe_") and callable(fn) and hasattr(fn, "gaframe_spec")}


def test_there_are_hooks_to_check():
    assert len(HOOKS) == 13


def test_every_hook_is_documented_with_exactly_its_arguments():
    text = (ROOT / "docs" / "hooks.md").read_text()
    documented = dict(re.findall(r"^## `(gaframe_\w+)\(([^)]*)\)`", text, flags=re.M))
    assert set(documented) == set(HOOKS)
    for name, fn in HOOKS.items():
        args = [a.strip() for a in documented[name].split(",") if a.strip()]
        assert args == list(inspect.signature(fn).parameters), name


def test_every_hook_has_a_test():
    tests = "".join(p.read_text() for p in [*ROOT.glob("tests/**/*.py"), *ROOT.glob("plugins/*/tests/*.py")])
    for name in HOOKS:
        if name.startswith("gaframe_run") or name == "gaframe_generation_done":
            assert f"def {name}(" in tests, name
        else:
            assert f"def {name}(" in tests or name.removeprefix("gaframe_") in tests, name


def test_every_hook_docstring_carries_an_example():
    for name, fn in HOOKS.items():
        assert "Example::" in (fn.__doc__ or "") and "hookimpl" in fn.__doc__, name


def test_the_readme_names_the_two_setup_commands_and_ci_runs_the_second():
    readme = (ROOT / "README.md").read_text()
    assert "bash scripts/demo" in readme and "bash scripts/test" in readme
    assert "bash scripts/test" in (ROOT / ".ci" / "run").read_text()
