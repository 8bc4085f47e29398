"""Bounds gym-auto estimated from random play are recorded in config.toml and rebuild the same perception."""

import tomllib

from gaframe.testing import invoke

RUN = ("--env", "gym", "--set", "id=CartPole-v1", "--seed", "1", "--evaluator", "serial", "--quiet")


def rows(path):
    return [line.split(",")[:5] for line in (path / "history.csv").read_text().splitlines()]


def test_estimated_bounds_are_recorded_and_repeat_the_run(tmp_path):
    first = invoke("run", *RUN, "--generations", "3", "--out", tmp_path / "a")
    assert first.code == 0, first.err
    bounds = tomllib.loads((tmp_path / "a" / "config.toml").read_text())["options"]["perception"]["bounds"]
    assert len(bounds) == 4 and all(low < high for low, high in bounds)  # CartPole's four dimensions
    assert bounds[1][1] < 1e6  # the cart's velocity is unbounded in the space: the bound came from random play
    again = invoke("run", "--config", tmp_path / "a" / "config.toml", "--quiet", "--out", tmp_path / "b")
    assert again.code == 0, again.err
    assert rows(tmp_path / "a") == rows(tmp_path / "b")
    resumed = invoke("resume", tmp_path / "a", "--generations", "4", "--quiet")  # the record is what it played
    assert resumed.code == 0, resumed.err
