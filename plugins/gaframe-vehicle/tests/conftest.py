import pytest

from gaframe.cli import main


@pytest.fixture
def gaframe(capsys):
    """Call `gaframe ...` in this process; returns (exit code, stdout, stderr)."""

    def call(*args):
        capsys.readouterr()
        try:
            main([str(a) for a in args])
            code = 0
        except SystemExit as exc:
            code = int(exc.code or 0)
        out = capsys.readouterr()
        return code, out.out, out.err

    return call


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
