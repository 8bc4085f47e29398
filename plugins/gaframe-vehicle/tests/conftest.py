import pytest

from gaframe.testing import invoke


@pytest.fixture
def gaframe():
    """Call `gaframe ...` in this process; unpacks as (exit code, stdout, stderr)."""
    return invoke


BOX = """\
# a 40 x 40 box with the vehicle in the middle, heading east (0 degrees)
start 0 0 0
wall -20 -20 20 -20
wall 20 -20 20 20
wall 20 20 -20 20
wall -20 20 -20 -20
gate -15 -20 -15 -10
gate -10 -20 -10 -10
gate -5 -20 -5 -10
"""


@pytest.fixture
def box(tmp_path):
    """Write a course: the box plus extra lines; returns its path."""

    def make(*extra: str, name: str = "box.course"):
        path = tmp_path / name
        path.write_text(BOX + "".join(line + "\n" for line in extra))
        return path

    return make
