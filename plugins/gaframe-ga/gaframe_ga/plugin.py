"""Registers the engine and operators with gaframe."""

from gaframe import EngineSpec, OperatorSpec, hookimpl


@hookimpl
def gaframe_engines():
    yield EngineSpec(
        name="generational",
        factory="gaframe_ga.engine:GenerationalGA",
        summary="generational GA with elitism: select, cross over, mutate the whole population",
    )


@hookimpl
def gaframe_variation_operators():
    yield OperatorSpec(name="one-point", operator="crossover", factory="gaframe_ga.operators:OnePoint",
                       summary="one cut point; children swap the tails")
    yield OperatorSpec(name="two-point", operator="crossover", factory="gaframe_ga.operators:TwoPoint",
                       summary="two cut points; children swap the middle")
    yield OperatorSpec(name="uniform", operator="crossover", factory="gaframe_ga.operators:Uniform",
                       summary="each bit from either parent (option: swap_probability=0.5)")
    yield OperatorSpec(name="bitflip", operator="mutation", factory="gaframe_ga.operators:BitFlip",
                       summary="per bit: each bit flips with probability rate")
    yield OperatorSpec(name="entry", operator="mutation", factory="gaframe_ga.operators:EntryMutation",
                       summary="per entry: each table entry is redrawn at random with probability rate")
