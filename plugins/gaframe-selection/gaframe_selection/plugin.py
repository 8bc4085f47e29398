"""Registers the four selection schemes with gaframe."""

from gaframe import SelectionSpec, hookimpl


@hookimpl
def gaframe_selection_schemes():
    yield SelectionSpec(name="roulette", factory="gaframe_selection.schemes:Roulette",
                        summary="fitness-proportionate (uniform when every fitness is 0)")
    yield SelectionSpec(name="tournament", factory="gaframe_selection.schemes:Tournament",
                        summary="best of `size` drawn with replacement (option: size=3)")
    yield SelectionSpec(name="rank", factory="gaframe_selection.schemes:Rank",
                        summary="linear ranking (option: pressure in [1, 2], default 2)")
    yield SelectionSpec(name="truncation", factory="gaframe_selection.schemes:Truncation",
                        summary="uniform among the best `fraction` (option: fraction=0.5)")
