"""The plugin contract: every hook gaframe calls, in one place.

A plugin is a module (or object) with functions decorated by ``gaframe.hookimpl``
and named like the specs below, registered through the ``gaframe`` entry-point
group::

    [project.entry-points.gaframe]
    mygame = "mygame.plugin"

Registry hooks are called once, when the registry is built, and yield spec
dataclasses; their factories are imported only when a run uses them. Observer
hooks are called once per run or per generation, never inside an episode.
The full reference, with a section per hook, is ``docs/hooks.md``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Iterable

import pluggy

from gaframe.contract.errors import GaframeDeprecationWarning

if TYPE_CHECKING:
    from gaframe.contract.observed import GenerationStats, RunResult, RunView
    from gaframe.contract.specs import (
        ActionCodecSpec,
        CrossoverSpec,
        EngineSpec,
        EnvironmentSpec,
        EvaluatorSpec,
        FitnessSpec,
        MutationSpec,
        OperatorSpec,
        PerceptionSpec,
        SelectionSpec,
        TrackerSpec,
    )

PROJECT = "gaframe"
hookspec = pluggy.HookspecMarker(PROJECT)
hookimpl = pluggy.HookimplMarker(PROJECT)


@hookspec
def gaframe_environments() -> Iterable[EnvironmentSpec]:
    """Yield the games this plugin provides (``--env``).

    Example::

        @gaframe.hookimpl
        def gaframe_environments():
            yield EnvironmentSpec(
                name="echo",
                factory="gaframe_echo.env:EchoEnv",
                summary="repeat the code you see",
                perception="echo-code", codec="echo-actions", fitness="echo-score",
            )
    """


@hookspec
def gaframe_perceptions() -> Iterable[PerceptionSpec]:
    """Yield perceptions (``--perception``): observation -> n-bit code.

    Example::

        @gaframe.hookimpl
        def gaframe_perceptions():
            yield PerceptionSpec(name="echo-code", factory="gaframe_echo.env:EchoPerception")
    """


@hookspec
def gaframe_action_codecs() -> Iterable[ActionCodecSpec]:
    """Yield action codecs (``--codec``): k-bit code -> action, one name per code.

    Example::

        @gaframe.hookimpl
        def gaframe_action_codecs():
            yield ActionCodecSpec(name="echo-actions", factory="gaframe_echo.env:EchoCodec")
    """


@hookspec
def gaframe_fitness_functions() -> Iterable[FitnessSpec]:
    """Yield fitness functions (``--fitness``): ``Episodes`` -> array in [0, 1].

    Example::

        @gaframe.hookimpl
        def gaframe_fitness_functions():
            yield FitnessSpec(name="echo-score", factory="gaframe_echo.env:EchoScore")
    """


@hookspec
def gaframe_engines() -> Iterable[EngineSpec]:
    """Yield search engines (``--engine``) with an ask/tell interface.

    Example::

        @gaframe.hookimpl
        def gaframe_engines():
            yield EngineSpec(name="generational", factory="gaframe_ga.engine:GenerationalGA")
    """


@hookspec
def gaframe_selection_schemes() -> Iterable[SelectionSpec]:
    """Yield selection schemes (``--selection``): fitness -> parent indices.

    Example::

        @gaframe.hookimpl
        def gaframe_selection_schemes():
            yield SelectionSpec(name="tournament", factory="gaframe_selection.schemes:Tournament")
    """


@hookspec
def gaframe_crossovers() -> Iterable[CrossoverSpec]:
    """Yield crossover operators (``--crossover``): two parent arrays -> a bool swap mask.

    Example::

        @gaframe.hookimpl
        def gaframe_crossovers():
            yield CrossoverSpec(name="uniform", factory="gaframe_ga.operators:Uniform")
    """


@hookspec
def gaframe_mutations() -> Iterable[MutationSpec]:
    """Yield mutation operators (``--mutation``): a bit array -> a mutated copy.

    Example::

        @gaframe.hookimpl
        def gaframe_mutations():
            yield MutationSpec(name="bitflip", factory="gaframe_ga.operators:BitFlip")
    """


@hookspec(warn_on_impl=GaframeDeprecationWarning(
    "gaframe_variation_operators is deprecated since gaframe 0.2: yield CrossoverSpec from "
    "gaframe_crossovers and MutationSpec from gaframe_mutations"))
def gaframe_variation_operators() -> Iterable[OperatorSpec]:
    """Deprecated (0.1): yield crossover and mutation operators from one hook.

    Still called; use ``gaframe_crossovers`` and ``gaframe_mutations`` instead.

    Example::

        @gaframe.hookimpl
        def gaframe_variation_operators():
            yield OperatorSpec(name="uniform", operator="crossover",
                               factory="gaframe_ga.operators:Uniform")
    """


@hookspec
def gaframe_evaluators() -> Iterable[EvaluatorSpec]:
    """Yield evaluators (``--evaluator``): genomes -> fitness.

    Example::

        @gaframe.hookimpl
        def gaframe_evaluators():
            yield EvaluatorSpec(name="serial", factory="gaframe.runtime.evaluators:SerialEvaluator")
    """


@hookspec
def gaframe_trackers() -> Iterable[TrackerSpec]:
    """Yield experiment trackers (``--track``): a run's parameters, metrics and files, logged elsewhere.

    A tracker logs only for a run that names it. Its factory takes the run's ``[track.NAME]`` options
    and builds an object with ``start``, ``log`` and ``finish`` (see ``gaframe.Tracker``).

    Example::

        @gaframe.hookimpl
        def gaframe_trackers():
            yield TrackerSpec(name="mlflow", factory="gaframe_mlflow.tracker:MlflowTracker")
    """


@hookspec
def gaframe_run_started(run: RunView) -> None:
    """Called once before the first generation is evaluated.

    Example::

        @gaframe.hookimpl
        def gaframe_run_started(run):
            print("starting", run.config.env, "in", run.directory.path)
    """


@hookspec
def gaframe_generation_done(run: RunView, stats: GenerationStats) -> Any:
    """Called after each generation. Return ``True`` to stop the run early.

    Example::

        @gaframe.hookimpl
        def gaframe_generation_done(run, stats):
            return stats.best >= 0.99 and stats.generation >= 10
    """


@hookspec
def gaframe_run_finished(run: RunView, result: RunResult) -> None:
    """Called once after the run's files are written.

    Example::

        @gaframe.hookimpl
        def gaframe_run_finished(run, result):
            print("solved" if result.solved else "not solved", result.best_fitness)
    """
