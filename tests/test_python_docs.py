"""docs/python.md cannot go stale: its code blocks run here, in order, in one namespace."""

import re
from pathlib import Path

DOC = Path(__file__).parent.parent / "docs" / "python.md"


def test_every_code_block_of_the_python_page_runs(tmp_path, monkeypatch, capsys):
    blocks = re.findall(r"^```python\n(.*?)^```", DOC.read_text(), flags=re.M | re.S)
    assert len(blocks) >= 8
    monkeypatch.chdir(tmp_path)  # anything a block writes by accident lands here
    namespace: dict = {}
    for i, block in enumerate(blocks, 1):
        exec(compile(block, f"{DOC.name} block {i}", "exec"), namespace)
    out = capsys.readouterr().out
    assert "Result(maze: best_fitness=" in out and "solved at generation" in out
    assert list(tmp_path.iterdir()) == []  # the page writes only where it says (a temporary folder)
