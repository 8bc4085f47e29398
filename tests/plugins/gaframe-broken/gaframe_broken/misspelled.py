"""Mistake: a hook name misspelled (``gaframe_selection_scheme``, no final s): gaframe never calls it."""

from gaframe import SelectionSpec, hookimpl


@hookimpl
def gaframe_selection_scheme():
    yield SelectionSpec(name="misspelled-hook", factory="gaframe_broken.misspelled:Uniform")


class Uniform:
    def __call__(self, fitness, count, rng):
        return rng.integers(0, len(fitness), size=count)
