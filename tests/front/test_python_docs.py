"""docs/python.md cannot go stale: its code blocks run here, in order, in one namespace."""

import os
import re
import sys
from pathlib import Path

from gaframe.runtime.registry import get_registry

DOC = Path(__file__).parents[2] / "docs" / "python.md"


def test_every_code_block_of_the_python_page_runs(tmp_path, monkeypatch, capsys):
    blocks = re.findall(r"^```python\n(.*?)^```", DOC.read_text(), flags=re.M | re.S)
    assert len(blocks) >= 8
    monkeypatch.chdir(tmp_path)  # anything a block writes by accident lands here
    examples = str(DOC.parent / "examples")  # the page's plugin module, as its reader puts it on sys.path
    monkeypatch.syspath_prepend(examples)
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([examples, os.environ.get("PYTHONPATH", "")]))
    before = os.environ.get("GAFRAME_PLUGINS")
    monkeypatch.delenv("GAFRAME_PLUGINS", raising=False)
    namespace: dict = {}
    try:
        for i, block in enumerate(blocks, 1):
            exec(compile(block, f"{DOC.name} block {i}", "exec"), namespace)
    finally:  # the page registered docs/examples/corridor.py: no other test sees it
        sys.modules.pop("corridor", None)
        monkeypatch.undo()
        if before is None:
            os.environ.pop("GAFRAME_PLUGINS", None)
        get_registry(refresh=True)
    out = capsys.readouterr().out
    assert "Result(corridor: best_fitness=" in out
    assert "Result(maze: best_fitness=" in out and "solved at generation" in out
    assert list(tmp_path.iterdir()) == []  # the page writes only where it says (a temporary folder)
