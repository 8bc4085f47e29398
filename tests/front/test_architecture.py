"""The kernel's layers hold: each imports only the layers below it, no import circle anywhere, and
plugins import only ``gaframe`` and ``gaframe.testing``.

Read statically from the source (every ``import``, function-level ones included), so a lazy
import that points up is caught as surely as one at the top of a module. ``docs/design.md``
draws the same layers.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
_spec = importlib.util.spec_from_file_location("kernel_shape", ROOT / "scripts" / "kernel_shape.py")
shape = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(shape)  # the reading scripts/kernel_shape.py prints, asserted here
KERNEL = ROOT / "gaframe"
#: the layers, lowest first; a top-level module of gaframe/ is a front door
LAYERS = ("contract", "runtime", "tools", "front")
PUBLIC = {"gaframe", "gaframe.testing"}


def module_name(path: Path) -> str:
    return shape.module_name(ROOT, path)


def kernel_modules() -> dict[str, Path]:
    return {module_name(p): p for p in sorted(KERNEL.rglob("*.py"))}


def layer(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 2 or (len(parts) == 2 and parts[1] in LAYERS) else "front"


def imported(path: Path, modules: set[str] | None = None) -> set[str]:
    return shape.imports(ROOT, path, modules or set())


def graph() -> dict[str, set[str]]:
    modules = kernel_modules()
    names = set(modules)
    return {name: {m for m in imported(path, names) if m in names and m != name} for name, path in modules.items()}


def test_the_kernel_is_layered_in_folders():
    folders = {p.name for p in KERNEL.iterdir() if p.is_dir() and (p / "__init__.py").exists()}
    assert folders == {"contract", "runtime", "tools"}
    front = {p.name for p in KERNEL.glob("*.py")}
    assert front == {"__init__.py", "__main__.py", "_moved.py", "api.py", "cli.py", "testing.py"}


def test_no_module_imports_a_layer_above_its_own():
    upward = []
    for module, targets in graph().items():
        for target in targets:
            if LAYERS.index(layer(target)) > LAYERS.index(layer(module)):
                upward.append(f"{module} ({layer(module)}) imports {target} ({layer(target)})")
    assert not upward, "\n".join(sorted(upward))


def test_the_contract_imports_nothing_else_of_gaframe():
    outside = sorted(f"{m} imports {t}" for m, targets in graph().items() if layer(m) == "contract"
                     for t in targets if layer(t) != "contract")
    assert not outside, "\n".join(outside)


circles = shape.circles


def test_there_is_no_import_circle():
    assert circles(graph()) == []


def test_the_circle_finder_finds_one():
    # the test above can fail: a circle of three, and one of two beside a clean chain
    assert circles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"e"}, "e": set()}) == [["a", "b", "c"]]
    assert circles({"x": {"y"}, "y": {"x"}}) == [["x", "y"]]


def plugin_sources() -> list[Path]:
    """Every module of every plugin distribution: the built-in ones under plugins/ and the
    third-party ones the tests install from tests/plugins/."""
    sources = []
    for folder in sorted((ROOT / "plugins").iterdir()) + sorted((ROOT / "tests" / "plugins").iterdir()):
        if (folder / "pyproject.toml").exists():
            sources += [p for p in folder.rglob("*.py") if "tests" not in p.relative_to(folder).parts]
    return sources


def test_plugins_import_only_the_public_surface():
    sources = plugin_sources()
    assert len(sources) > 40  # every built-in plugin's modules, not an empty glob
    deeper = sorted(f"{p.relative_to(ROOT)} imports {m}" for p in sources for m in imported(p) if m not in PUBLIC)
    assert not deeper, "\n".join(deeper)


@pytest.mark.parametrize("code, caught", [
    ("from gaframe.runtime.registry import get_registry", "gaframe.runtime.registry"),
    ("def f():\n    from gaframe.contract import checks", "gaframe.contract"),
    ("import gaframe.run", "gaframe.run"),
    ("from gaframe import testing", "gaframe"),
])
def test_the_import_reader_sees_deep_and_lazy_imports(tmp_path, code, caught):
    source = tmp_path / "mod.py"
    source.write_text(code)
    assert caught in imported(source)
