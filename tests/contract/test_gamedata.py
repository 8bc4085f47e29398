"""Course, level and map files: limits checked before anything is allocated, right line numbers.

Each file here once hung a run or tried to allocate gigabytes (a wall at 1e6 m, 1,500 enemies,
a one-row map of 900,000 cells); each is now one line and exit status 2, fast, with nothing
left behind. Line numbers count ``\\n`` only, as an editor does: a form feed or a Unicode line
separator inside a line does not shift them.
"""

import time

import pytest

from gaframe.contract.gamedata import MAX_DATA_BYTES, numbered_lines

OVAL = """start 5 3 0
wall 0 0 40 0
wall 40 0 40 20
wall 40 20 0 20
wall 0 20 0 0
wall 10 6 30 6
wall 30 6 30 14
wall 30 14 10 14
wall 10 14 10 6
gate 20 0 20 6
gate 40 10 30 10
gate 20 14 20 20
gate 0 10 10 10
"""

LEVEL_ROWS = ["." * 20, "..S...........F.....", "#" * 20]


def level(columns=20, enemies=0):
    top = "." * columns
    start = ("..S" + "E" * enemies).ljust(columns - 3, ".") + "F.."
    return "\n".join([top, start, "#" * columns]) + "\n"


CASES = [
    pytest.param("vehicle", "course", "far.course", "wall 0 0 1e6 3\n" + OVAL,
                 "far.course:1: wall coordinates must lie within ±200 m", id="course-wall-at-1e6"),
    pytest.param("vehicle", "course", "walls.course", OVAL + "wall 1 1 2 2\n" * 5001,
                 "walls.course: 5,009 walls; at most 5,000 are allowed", id="course-too-many-walls"),
    pytest.param("vehicle", "course", "ff.course", "start 5 3 0\n\x0cwall 1 2 x 4\n",
                 "ff.course:2: wall values must be numbers", id="course-form-feed-line-number"),
    pytest.param("platformer", "level", "enemies.level", level(columns=200, enemies=150),
                 "enemies.level: 150 enemies; at most 64 are allowed", id="level-too-many-enemies"),
    pytest.param("platformer", "level", "wide.level", level(columns=1500),
                 "wide.level: 1,500 columns; at most 1,024 are allowed", id="level-too-wide"),
    pytest.param("platformer", "level", "sep.level", "\n".join(LEVEL_ROWS[:2] + ["##\u2028" + "#" * 17]) + "\n",
                 "sep.level:3: unknown tile '\\u2028' in column 3", id="level-line-separator"),
    pytest.param("maze", "map", "row.map", "S1" + "." * 900_000 + "\n",
                 "row.map: 900,002 columns; at most 256 are allowed", id="map-one-long-row"),
    pytest.param("maze", "map", "sep.map", "#####\n#S.1#\n\u2028#\n",
                 "sep.map:3: row is 2 cells wide; the first row is 5", id="map-line-separator"),
    pytest.param("maze", "map", "huge.map", "#" * (MAX_DATA_BYTES + 1),
                 f"is {MAX_DATA_BYTES + 1:,} bytes; a map file may hold at most {MAX_DATA_BYTES:,}", id="map-too-big"),
]


@pytest.mark.parametrize("env, option, name, text, message", CASES)
def test_a_data_file_beyond_the_limits_is_one_line_and_fast(gaframe, tmp_path, env, option, name, text, message):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    start = time.monotonic()
    result = gaframe("run", "--env", env, "--set", f"{option}={path}", "--out", tmp_path / "run", "--quiet")
    assert result.code == 2, result.err
    assert result.err.count("\n") == 1 and result.err.startswith("error: ") and message in result.err, result.err
    assert time.monotonic() - start < 20
    assert not (tmp_path / "run").exists()


@pytest.mark.parametrize("env, setting, message", [
    ("vehicle", "laps=100000000", "laps must be an integer in [1, 100]"),
    ("vehicle", "sensor_range=1e9", "sensor_range must be a number at most 50 m"),
    ("vehicle", "max_steps=100000000000", "max_steps must be an integer in [0, 10,000,000]"),
    ("maze", "steps_per_item=1000000000000", "steps_per_item must be an integer in [0, 1,000,000]"),
    ("maze", "map_seed=-1", "map_seed must be an integer >= 0"),
    ("platformer", "level_seed=-1", "level_seed must be an integer >= 0"),
    ("platformer", "max_ticks=100000000000", "max_ticks must be an integer in [0, 10,000,000]"),
])
def test_an_option_that_would_run_for_hours_is_refused(gaframe, tmp_path, env, setting, message):
    result = gaframe("run", "--env", env, "--set", setting, "--out", tmp_path / "run", "--quiet")
    assert result.code == 2 and message in result.err and result.err.count("\n") == 1, result.err
    assert not (tmp_path / "run").exists()


def test_lines_are_numbered_as_an_editor_numbers_them():
    text = "a\x0cb\nc\u2028d\r\ne\x1cf\n"
    assert numbered_lines(text) == [(1, "a\x0cb"), (2, "c\u2028d"), (3, "e\x1cf"), (4, "")]
    assert len(text.splitlines()) == 6  # what the parsers used before: two lines too many
