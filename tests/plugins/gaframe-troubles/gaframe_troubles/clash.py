"""Registers a selection scheme under a name gaframe-selection already uses."""

from gaframe import SelectionSpec, hookimpl


@hookimpl
def gaframe_selection_schemes():
    yield SelectionSpec(name="tournament", factory="gaframe_troubles.clash:Tournament")


class Tournament:
    def __call__(self, fitness, count, rng):
        return rng.integers(0, len(fitness), size=count)
