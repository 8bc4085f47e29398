"""The kernel's shape, read from its source: modules and lines per layer, the largest class, module
and function, import circles, and the plugins' imports below the public surface.

    python scripts/kernel_shape.py [ROOT]      # ROOT: a checkout (default: this one)

Run it on a checkout of the commit before a change and on the change to compare them. A module's
layer is its folder under gaframe/ (``contract``, ``runtime``, ``tools``); a top-level module is
a front door, or, in a flat kernel, ``flat``. Imports are read statically, function-level ones
included; the public surface a plugin may import is ``gaframe`` and ``gaframe.testing``.
"""

from __future__ import annotations

import ast
import sys
from collections import defaultdict
from pathlib import Path

PUBLIC = {"gaframe", "gaframe.testing"}


def module_name(root: Path, path: Path) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imports(root: Path, path: Path, modules: set[str]) -> set[str]:
    """Every gaframe module ``path`` imports, anywhere in it (function-level imports too): ``from gaframe.x
    import y`` counts as ``gaframe.x.y`` where that is one of ``modules``, else as ``gaframe.x``."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    own = module_name(root, path) if path.is_relative_to(root) else path.stem
    package = own if path.name == "__init__.py" else own.rpartition(".")[0]
    out: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names if a.name.split(".")[0] == "gaframe")
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join(package.split(".")[: len(package.split(".")) - node.level + 1] + ([base] if base else []))
            if base.split(".")[0] != "gaframe":
                continue
            for alias in node.names:
                sub = f"{base}.{alias.name}"
                out.add(sub if sub in modules else base)
    return out


def circles(edges: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(edges.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return found


def main() -> None:
    root = Path(sys.argv[1] if len(sys.argv) > 1 else Path(__file__).resolve().parents[1]).resolve()
    kernel = root / "gaframe"
    files = {module_name(root, p): p for p in sorted(kernel.rglob("*.py"))}
    layered = any(p.is_dir() for p in kernel.iterdir() if p.name != "__pycache__")
    per_layer: dict[str, list[int]] = defaultdict(lambda: [0, 0])
    largest = {"module": ("", 0), "class": ("", 0), "function": ("", 0)}
    for name, path in files.items():
        text = path.read_text(encoding="utf-8")
        lines = text.count("\n")
        parts = name.split(".")
        folder = parts[1] if len(parts) > 2 or (len(parts) == 2 and (kernel / parts[1]).is_dir()) else None
        layer = folder or ("front" if layered else "flat")
        per_layer[layer][0] += 1
        per_layer[layer][1] += lines
        if lines > largest["module"][1]:
            largest["module"] = (name, lines)
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, ast.ClassDef):
                size = node.end_lineno - node.lineno + 1
                if size > largest["class"][1]:
                    largest["class"] = (f"{name}.{node.name}", size)
            elif isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                size = node.end_lineno - node.lineno + 1
                if size > largest["function"][1]:
                    largest["function"] = (f"{name}:{node.name}", size)
    names = set(files)
    edges = {n: {m for m in imports(root, p, names) if m in names and m != n} for n, p in files.items()}
    deep = []
    for folder in sorted((root / "plugins").iterdir()):
        for path in sorted(folder.rglob("*.py")):
            if "tests" in path.relative_to(folder).parts:
                continue
            tree_imports = imports(root, path, set())  # `from gaframe import x` is the package, whatever x is
            deep += [f"{path.relative_to(root)} -> {m}" for m in sorted(tree_imports) if m not in PUBLIC]
    print(f"kernel: {sum(v[0] for v in per_layer.values())} modules, {sum(v[1] for v in per_layer.values())} lines")
    for layer in ("contract", "runtime", "tools", "front", "flat"):
        if layer in per_layer:
            print(f"  {layer:<9} {per_layer[layer][0]:>3} modules {per_layer[layer][1]:>6} lines")
    for what, (name, size) in largest.items():
        print(f"largest {what}: {name} ({size} lines)")
    found = circles(edges)
    print(f"import circles: {len(found)}" + "".join(f"\n  {' <-> '.join(c)}" for c in found))
    print(f"plugin imports below the public surface: {len(deep)}" + "".join(f"\n  {d}" for d in deep))


if __name__ == "__main__":
    main()
