"""Mistake: the right hook name without ``@gaframe.hookimpl``: gaframe never calls it."""

from gaframe import SelectionSpec


def gaframe_selection_schemes():
    yield SelectionSpec(name="undecorated-hook", factory="gaframe_broken.undecorated:Uniform")


class Uniform:
    def __call__(self, fitness, count, rng):
        return rng.integers(0, len(fitness), size=count)
