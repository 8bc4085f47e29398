import json

import numpy as np
import pytest


@pytest.fixture
def round_trips():
    """``round_trips(make, kept)``: the state of ``make(seed)``'s engine, after 0, 1 and 5 generations of
    onemax, is plain data (arrays and JSON), and a copy restored from it breeds on exactly as the
    original, with the same ``kept`` attributes (e.g. the members and their fitness). Returns the
    last engine played."""

    def check(make, kept):
        for played in (0, 1, 5):
            e = make(3)
            for _ in range(played):
                e.tell(e.ask().mean(axis=1))
            state = e.state()
            arrays = {k: v for k, v in state.items() if isinstance(v, np.ndarray)}
            json.dumps({k: v for k, v in state.items() if k not in arrays})  # the rest is JSON
            copy = make(99)
            copy.restore({k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in state.items()})
            for _ in range(4):
                f = e.ask().mean(axis=1)
                assert np.array_equal(copy.ask(), e.ask())
                e.tell(f)
                copy.tell(f)
            assert copy.generation == e.generation == played + 4
            for name in kept:
                assert np.array_equal(getattr(copy, name), getattr(e, name)), name
        return e

    return check
