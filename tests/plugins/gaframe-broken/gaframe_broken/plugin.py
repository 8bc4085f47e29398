"""Registers the nibble game and every broken component, with the gaframe 0.2 hooks."""

from gaframe import (ActionCodecSpec, CrossoverSpec, EngineSpec, EnvironmentSpec, EvaluatorSpec, FitnessSpec,
                     MutationSpec, PerceptionSpec, SelectionSpec, hookimpl)

G = "gaframe_broken.game"
C = "gaframe_broken.components"

#: The games the nibble components are made for: nibble and its broken variants.
BROKEN_GAMES = {
    "old-gym-step": ("OldGymStep", "step returns old gym's 4-tuple (obs, reward, done, info)", False),
    "old-gym-reset": ("OldGymReset", "reset returns only the observation", False),
    "falsely-deterministic": ("FalselyDeterministic", "declared deterministic; its episodes depend on the seed",
                              True),
    "batch-info-columns": ("BatchInfoColumns", "rollout_batch names an info column unlike the reference path",
                           False),
    "batch-short-rows": ("BatchShortRows", "rollout_batch returns one row fewer than the tables", False),
    "never-ends": ("NeverEnds", "an episode never ends", False),
    "hangs-in-step": ("HangsInStep", "a step never returns for some tables", False),
    "raises-mid-episode": ("RaisesMidEpisode", "a step raises for some tables", False),
    "renders-badly": ("RendersBadly", "render() raises", False),
    "batch-says-won": ("BatchSaysWon", "rollout_batch reports every answer right", False),
    "batch-half-steps": ("BatchHalfSteps", "rollout_batch counts half steps", False),
    "supports-batch-raises": ("SupportsBatchRaises", "supports_batch raises", False),
    "numpy-refuses": ("NumpyRefuses", "reset passes numpy a bad value", False),
    "draws-nothing": ("DrawsNothing", "draw() writes no picture", False),
    "batch-plays-its-own": ("BatchPlaysItsOwn", "rollout_batch plays its own perception and codec, never the run's",
                            False),
}
#: Games whose spec is wrong, not their code: (summary, perception, codec).
MISDECLARED = {
    "misdeclared-default": ("its default perception declares another game (a typo)", "nibble-code-typo",
                            "nibble-answers"),
    "missing-default-codec": ("its default codec is registered by nobody", "nibble-code", "nibble-answerz"),
    "blames-the-perception": ("its default perception is off-by-one", "off-by-one", "nibble-answers"),
}
NIBBLE = ("nibble", "nibble-lengths", "qualified-default", "draws-with-envs", *BROKEN_GAMES, *MISDECLARED)


@hookimpl
def gaframe_environments():
    yield EnvironmentSpec(name="nibble", factory=f"{G}:Nibble", summary="answer each random 4-bit code with it mod 4",
                          perception="nibble-code", codec="nibble-answers", fitness="nibble-score",
                          deterministic=False)
    for name, (factory, summary, deterministic) in BROKEN_GAMES.items():
        yield EnvironmentSpec(name=name, factory=f"{G}:{factory}", summary=f"nibble, but {summary}",
                              perception="nibble-code", codec="nibble-answers", fitness="nibble-score",
                              deterministic=deterministic)
    # not a mistake: a scenario option that is not a string (length: int), each scenario's value an int
    yield EnvironmentSpec(name="nibble-lengths", factory=f"{G}:Nibble", summary="nibble, episodes of each length",
                          perception="nibble-code", codec="nibble-answers", fitness="nibble-score",
                          deterministic=False, scenario_option="length")
    # not mistakes: a default named with its distribution, and a draw that takes the scenarios' envs
    yield EnvironmentSpec(name="qualified-default", factory=f"{G}:Nibble", summary="nibble, its perception qualified",
                          perception="gaframe-broken:nibble-code", codec="nibble-answers", fitness="nibble-score",
                          deterministic=False)
    yield EnvironmentSpec(name="draws-with-envs", factory=f"{G}:DrawsWithEnvs", summary="nibble, drawn with envs",
                          perception="nibble-code", codec="nibble-answers", fitness="nibble-score",
                          deterministic=False, scenario_option="length")
    for name, (summary, perception, codec) in MISDECLARED.items():
        yield EnvironmentSpec(name=name, factory=f"{G}:Nibble", summary=f"nibble, but {summary}",
                              perception=perception, codec=codec, fitness="nibble-score", deterministic=False)


@hookimpl
def gaframe_perceptions():
    yield PerceptionSpec(name="nibble-code", factory=f"{G}:NibbleCode", summary="the code shown (n=4)",
                         environments=NIBBLE)
    yield PerceptionSpec(name="off-by-one", factory=f"{C}:OffByOne", summary="16 - code: code 0 gives 16 = 2**n",
                         environments=("nibble", "blames-the-perception", "batch-plays-its-own"))
    yield PerceptionSpec(name="nibble-code-typo", factory=f"{G}:NibbleCode", summary="nibble-code, declared for 'nibbel'",
                         environments=("nibbel",))
    yield PerceptionSpec(name="float-code", factory=f"{C}:FloatCode", summary="float codes", environments=("nibble",))
    yield PerceptionSpec(name="minus-one", factory=f"{C}:MinusOne", summary="codes -1..14: -1 is out",
                         environments=("nibble",))
    yield PerceptionSpec(name="int-observation", factory=f"{C}:IntObservation",
                         summary="declares no game; reads the observation as one int")


@hookimpl
def gaframe_action_codecs():
    yield ActionCodecSpec(name="nibble-answers", factory=f"{G}:NibbleAnswers", summary="answers 0..3 (k=2)",
                          environments=NIBBLE)
    yield ActionCodecSpec(name="answers-but-three", factory=f"{C}:AnswersButThree",
                          summary="answers 0..2; decoding code 3 raises", environments=NIBBLE)


@hookimpl
def gaframe_fitness_functions():
    yield FitnessSpec(name="nibble-score", factory=f"{G}:NibbleScore", summary="share of right answers",
                      environments=NIBBLE)
    yield FitnessSpec(name="two-columns", factory=f"{C}:TwoColumns", summary="shape (N, 2)",
                      environments=("nibble",))
    yield FitnessSpec(name="finish-bonus", factory=f"{C}:FinishBonus", summary="1.5 for a finished episode",
                      environments=("nibble",))
    yield FitnessSpec(name="zero-over-zero", factory=f"{C}:ZeroOverZero", summary="0 / 0 = NaN",
                      environments=("nibble",))
    yield FitnessSpec(name="reads-missing-column", factory=f"{C}:ReadsMissingColumn",
                      summary="reads info['score'], which the game never reports", environments=("nibble",))


@hookimpl
def gaframe_selection_schemes():
    yield SelectionSpec(name="past-the-end", factory=f"{C}:PastTheEnd", summary="index len(fitness)")
    yield SelectionSpec(name="breaks-in-generation-3", factory=f"{C}:BreaksInGeneration3",
                        summary="a tournament for two generations, then index len(fitness)")
    yield SelectionSpec(name="bug-in-init", factory=f"{C}:BugInInit", summary="raises TypeError in __init__")


@hookimpl
def gaframe_crossovers():
    yield CrossoverSpec(name="int-mask", factory=f"{C}:IntMask", summary="an int64 swap mask")


@hookimpl
def gaframe_mutations():
    yield MutationSpec(name="float-bits", factory=f"{C}:FloatBits", summary="returns float64 bits")
    yield MutationSpec(name="in-place", factory=f"{C}:InPlace", summary="mutates and returns its input")


@hookimpl
def gaframe_engines():
    yield EngineSpec(name="float-genomes", factory=f"{C}:FloatGenomes", summary="ask() returns float64")
    yield EngineSpec(name="claims-fresh", factory=f"{C}:ClaimsFresh",
                     summary="declares fresh_arrays, breeds in the array it handed out")


@hookimpl
def gaframe_evaluators():
    yield EvaluatorSpec(name="drops-the-last", factory=f"{C}:DropsTheLast", summary="one fitness too few")
