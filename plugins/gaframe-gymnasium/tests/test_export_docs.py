"""Every Python block of docs/gymnasium-export.md, run in order in one namespace."""

import re
from pathlib import Path

DOC = Path(__file__).resolve().parents[3] / "docs" / "gymnasium-export.md"


def test_every_block_of_the_page_runs(capsys):
    blocks = re.findall(r"```python\n(.*?)```", DOC.read_text(), flags=re.S)
    assert len(blocks) >= 5
    namespace: dict = {"__name__": "gymnasium_export_doc"}
    for number, block in enumerate(blocks, 1):
        try:
            exec(compile(block, f"{DOC.name} block {number}", "exec"), namespace)
        except Exception as exc:  # pragma: no cover - shows which block broke
            raise AssertionError(f"block {number} of {DOC.name} fails: {exc!r}\n{block}") from exc
    out = capsys.readouterr().out
    assert "MultiBinary(5) Discrete(4)" in out and "(240, 480, 3) uint8" in out
