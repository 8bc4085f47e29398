"""history.csv's mean and std are numpy's, bit for bit (the run computes them in fewer calls)."""

import numpy as np
import pytest

from gaframe.runtime.loop import mean_std


@pytest.mark.parametrize("count", [2, 3, 8, 9, 100, 101, 1000])
def test_mean_std_are_numpys(count):
    rng = np.random.default_rng(count)
    for draw in (rng.random(count), np.round(rng.random(count), 2), rng.random(count) ** 8, np.full(count, 0.3)):
        values = draw.copy()
        assert mean_std(values) == (float(draw.mean()), float(draw.std()))
        assert np.array_equal(values, draw)  # the input is left alone
