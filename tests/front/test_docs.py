"""Meta-tests that keep the contract honest (after datasette's)."""

import ast
import inspect
import re
from pathlib import Path

from gaframe.contract import hookspecs

ROOT = Path(__file__).parents[2]
HOOKS = {name: fn for name, fn in vars(hookspecs).items()
         if name.startswith("gaframe_") and callable(fn) and hasattr(fn, "gaframe_spec")}


def test_there_are_hooks_to_check():
    assert len(HOOKS) == 14


def test_every_hook_is_documented_with_exactly_its_arguments():
    text = (ROOT / "docs" / "hooks.md").read_text()
    documented = dict(re.findall(r"^## `(gaframe_\w+)\(([^)]*)\)`", text, flags=re.M))
    assert set(documented) == set(HOOKS)
    for name, fn in HOOKS.items():
        args = [a.strip() for a in documented[name].split(",") if a.strip()]
        assert args == list(inspect.signature(fn).parameters), name


def hook_implementations(paths) -> set[str]:
    """Names of functions decorated with ``hookimpl`` (any spelling) in these files."""
    found = set()
    for path in paths:
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.FunctionDef) and any("hookimpl" in ast.unparse(d) for d in node.decorator_list):
                found.add(node.name)
    return found


def test_every_hook_is_implemented_by_something_the_tests_install_or_register():
    """Each hook has a real implementation in a test module or a test distribution, so a test calls it."""
    files = [*ROOT.glob("tests/**/test_*.py"), *ROOT.glob("tests/plugins/*/*/*.py"), *ROOT.glob("plugins/*/tests/*.py")]
    missing = set(HOOKS) - hook_implementations(files)
    assert not missing, f"no test implements {sorted(missing)}"


def test_every_hook_docstring_carries_an_example():
    for name, fn in HOOKS.items():
        assert "Example::" in (fn.__doc__ or "") and "hookimpl" in fn.__doc__, name


def test_the_readme_names_the_two_setup_commands_and_ci_runs_the_second():
    readme = (ROOT / "README.md").read_text()
    assert "bash scripts/demo" in readme and "bash scripts/test" in readme
    assert "bash scripts/test" in (ROOT / ".ci" / "run").read_text()


def test_every_test_the_error_page_names_exists():
    text = (ROOT / "docs" / "errors.md").read_text()
    named = re.findall(r"`((?:tests|plugins)/[\w/.-]+\.py)::(\w+)`", text)
    assert len(named) >= 15
    for path, name in named:
        assert f"def {name}(" in (ROOT / path).read_text(), f"{path}::{name}"
