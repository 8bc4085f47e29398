"""Registers the engine and operators with gaframe."""

from gaframe import CrossoverSpec, EngineSpec, MutationSpec, hookimpl


@hookimpl
def gaframe_engines():
    yield EngineSpec(
        name="generational",
        factory="gaframe_ga.engine:GenerationalGA",
        summary="generational GA with elitism: select, cross over, mutate the whole population",
    )
    yield EngineSpec(name="random-sampling", factory="gaframe_ga.baselines:RandomSearch",
                     summary="a control: a fresh random population every generation, the same budget as the GA")
    yield EngineSpec(name="one-plus-one", factory="gaframe_ga.baselines:OnePlusOne",
                     summary="a control: the (1+1) EA, a parent and its mutant (--population 2; budget = generations)")
    yield EngineSpec(name="crowding", factory="gaframe_ga.crowding:DeterministicCrowding",
                     summary="deterministic crowding: random pairs, each child replaces its nearer parent when "
                             "as fit (option: ties=child|parent)")
    yield EngineSpec(name="restricted-tournament", factory="gaframe_ga.replacement:RestrictedTournament",
                     summary="the GA's breeding; each child replaces the nearest of `window` random members when "
                             "as fit (options: window=10, ties=child|parent, mates=1: k > 1 mates each parent with the farthest of k)")
    yield EngineSpec(name="plus-selection", factory="gaframe_ga.plus:PlusSelection",
                     summary="(mu + lambda): the GA's breeding; the best N of members and children stay, ties to the "
                             "newer table (options: ties=child|parent, mates=1)")


@hookimpl
def gaframe_crossovers():
    yield CrossoverSpec(name="one-point", factory="gaframe_ga.operators:OnePoint",
                        summary="one cut point; children swap the tails")
    yield CrossoverSpec(name="two-point", factory="gaframe_ga.operators:TwoPoint",
                        summary="two cut points; children swap the middle")
    yield CrossoverSpec(name="uniform", factory="gaframe_ga.operators:Uniform",
                        summary="each bit from either parent (option: swap_probability=0.5)")


@hookimpl
def gaframe_mutations():
    yield MutationSpec(name="bitflip", factory="gaframe_ga.operators:BitFlip",
                       summary="per bit: each bit flips with probability rate")
    yield MutationSpec(name="entry", factory="gaframe_ga.operators:EntryMutation",
                       summary="per entry: each table entry is redrawn at random with probability rate")
