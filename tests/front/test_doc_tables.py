"""The game pages' results tables sit beside the command that made them (docs/tables.py); no sweep runs here."""

import importlib.util
import itertools
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[2]
spec = importlib.util.spec_from_file_location("doc_tables", ROOT / "docs" / "tables.py")
tables = importlib.util.module_from_spec(spec)
spec.loader.exec_module(tables)

FIXED = ["solved (95% interval)", "solved in generation 1", "median generations", "median seconds",
         "median best fitness", "random tables solving"]


def markdown_tables(text):
    """(start offset, header cells) of every markdown table on a page."""
    found = []
    for match in re.finditer(r"(?m)^(\|.*\|)\n\|( --- \|)+\n", text):
        found.append((match.start(), [c.strip() for c in match.group(1).strip("|").split("|")]))
    return found


@pytest.mark.parametrize("page", tables.PAGES)
def test_every_results_table_is_the_one_its_command_makes(page):
    text = (ROOT / "docs" / page).read_text()
    blocks = tables.blocks(text)
    assert blocks, f"{page} has no results block"
    for match, command in blocks:
        words, vary, out = tables.parse(command)
        assert "--seeds" in words and str(out).startswith("sweeps/")
        [(_, header)] = markdown_tables(match.group(2))
        assert header == [k.replace("_", " ") for k in vary] + FIXED
        rows = [line for line in match.group(2).splitlines() if line.startswith("| ") and "---" not in line][1:]
        settings = [[c.strip() for c in row.strip("|").split("|")][:len(vary)] for row in rows]
        assert settings == [list(p) for p in itertools.product(*vary.values())]
        for row in rows:
            solved = re.search(r"\| (\d+)/(\d+) \((\d\.\d\d)-(\d\.\d\d)\) \| (\d+)/(\d+) \|", row)
            assert solved, row
            n, gen1 = int(solved.group(2)), int(solved.group(5))
            assert gen1 <= int(solved.group(1)) <= n == int(solved.group(6))
            low, high = tables_wilson(int(solved.group(1)), n)
            assert (solved.group(3), solved.group(4)) == (f"{low:.2f}", f"{high:.2f}")


def tables_wilson(k, n):
    from gaframe.tools.sweep import wilson

    return wilson(k, n)


@pytest.mark.parametrize("page", tables.PAGES)
def test_no_results_table_stands_outside_a_block(page):
    """A table of runs solved is inside a results or output block, so its command is beside it."""
    text = (ROOT / "docs" / page).read_text()
    spans = [m.span() for m in tables.BLOCK.finditer(text)] + [m.span() for m in tables.OUTPUT.finditer(text)]
    for start, header in markdown_tables(text):
        if any("solved" in cell or "drove" in cell or "flag" in cell for cell in header):
            assert any(a <= start < b for a, b in spans), (page, header)


def test_every_output_block_names_its_command():
    for page in tables.PAGES:
        for match, command in tables.blocks((ROOT / "docs" / page).read_text(), tables.OUTPUT):
            assert command.split()[0] == "python" and (ROOT / command.split()[1]).is_file(), command


def test_the_pages_give_the_paper_fitness_beside_the_shaped_one():
    for page, paper, shaped in (("vehicle.md", "paper", "progress"), ("maze.md", "collected", "items"),
                                ("platformer.md", "paper-progress", "kept-progress")):
        varied = [tables.parse(command)[1] for _, command in tables.blocks((ROOT / "docs" / page).read_text())]
        assert any({paper, shaped} <= set(vary.get("fitness", ())) for vary in varied), page


def test_match_rewrites_only_the_output_blocks_whose_command_has_it(tmp_path):
    page = tmp_path / "page.md"
    block = "<!-- output: begin -->\n```sh\npython -c \"print('| {0} |')\"\n```\n\nold {0}\n<!-- output: end -->\n"
    page.write_text("intro\n" + block.format("first") + "between\n" + block.format("second") + "end\n")
    tables.regenerate(page, "gaframe", sweeps=False, only="second")
    text = page.read_text()
    assert "old first" in text and "old second" not in text and "| second |" in text
    assert text.startswith("intro\n") and "between\n" in text and text.endswith("end\n")
