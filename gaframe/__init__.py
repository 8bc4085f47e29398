"""gaframe: a genetic algorithm learns game-AI controllers as perception-action lookup tables.

``import gaframe`` imports no plugin. A plugin needs only what is exported here:
the hook marker and spec classes, the episode and table types, the engine's setup
object, the errors, the data-file helpers and, for evaluators, ``Problem`` and
``free_cores``, and ``spread`` and ``stretches`` for chunks that are samples of the population (imported on
first use, so ``import gaframe`` stays light); for an engine, ``Checked``
(the kernel's wrapper around the operators it hands over); for a bridge that builds components
as a run does, ``get_registry``; for an experiment tracker, ``TrackerSpec`` and the ``Tracker``
protocol with what it is handed (``RunView``, ``GenerationStats``, ``RunResult``).

For scripts and notebooks: ``evolve``, ``open_run``, ``load_policy``, ``make_engine`` and
``use_plugin`` (a plugin module without a distribution; ``docs/python.md``), also imported on
first use.
"""

import sys
from typing import Any

from gaframe import _moved
from gaframe.contract.checks import Checked
from gaframe.contract.episodes import Episode, Episodes
from gaframe.contract.errors import GaframeDeprecationWarning, GaframeError, PluginError
from gaframe.contract.gamedata import check_count, numbered_lines, one_scenario, read_data_file, scenario_names
from gaframe.contract.hookspecs import hookimpl
from gaframe.contract.outcome import WANTS, Outcome
from gaframe.contract.observed import GenerationStats, RunResult, RunView
from gaframe.contract.protocols import EngineSetup, Tracker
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
from gaframe.contract.table import TableLayout
from gaframe.runtime.rollout import rollout

__version__ = "0.3.5"

_moved.install(sys.modules[__name__])  # the 0.2 module paths (gaframe.run, gaframe.config, ...), with a warning, for one release

_LAZY = {"Problem": "gaframe.runtime.problem", "Task": "gaframe.runtime.problem",
         "free_cores": "gaframe.runtime.evaluators", "spread": "gaframe.runtime.evaluators",
         "stretches": "gaframe.runtime.evaluators", "get_registry": "gaframe.runtime.registry",
         "use_plugin": "gaframe.runtime.registry",
         "evolve": "gaframe.api", "open_run": "gaframe.api", "load_policy": "gaframe.api",
         "make_engine": "gaframe.api", "Result": "gaframe.api"}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'gaframe' has no attribute {name!r}")


__all__ = [
    "ActionCodecSpec",
    "Checked",
    "CrossoverSpec",
    "EngineSetup",
    "EngineSpec",
    "EnvironmentSpec",
    "Episode",
    "Episodes",
    "EvaluatorSpec",
    "FitnessSpec",
    "GaframeDeprecationWarning",
    "GaframeError",
    "GenerationStats",
    "MutationSpec",
    "OperatorSpec",
    "Outcome",
    "PerceptionSpec",
    "PluginError",
    "Problem",
    "Result",
    "RunResult",
    "RunView",
    "SelectionSpec",
    "TableLayout",
    "Task",
    "Tracker",
    "TrackerSpec",
    "WANTS",
    "check_count",
    "evolve",
    "free_cores",
    "get_registry",
    "hookimpl",
    "load_policy",
    "make_engine",
    "numbered_lines",
    "one_scenario",
    "open_run",
    "read_data_file",
    "rollout",
    "scenario_names",
    "spread",
    "stretches",
    "use_plugin",
]
