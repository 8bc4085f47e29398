"""Registers the novelty engine with gaframe."""

from gaframe import EngineSpec, hookimpl


@hookimpl
def gaframe_engines():
    yield EngineSpec(name="novelty", factory="gaframe_novelty.engine:NoveltyGA",
                     summary="the GA's breeding, parents ranked by fitness + weight * novelty of their behaviour "
                             "(options: weight=1.0, neighbours=15, archive=500, add=2, mates=1): for sparse rewards")
