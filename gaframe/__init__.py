"""gaframe: a genetic algorithm learns game-AI controllers as perception-action lookup tables.

``import gaframe`` imports no plugin. A plugin needs only what is exported here:
the hook marker and spec classes, the episode and table types, the engine's setup
object, the errors, the data-file helpers and, for evaluators, ``Problem`` and
``free_cores`` (imported on first use, so ``import gaframe`` stays light).

For scripts and notebooks: ``evolve``, ``open_run``, ``load_policy``, ``make_engine`` and
``use_plugin`` (a plugin module without a distribution; ``docs/python.md``), also imported on
first use.
"""

from typing import Any

from gaframe.errors import GaframeDeprecationWarning, GaframeError, PluginError
from gaframe.gamedata import check_count, numbered_lines, one_scenario, read_data_file, scenario_names
from gaframe.hookspecs import hookimpl
from gaframe.protocols import EngineSetup
from gaframe.rollout import Episode, Episodes, rollout
from gaframe.specs import (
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
)
from gaframe.table import TableLayout

__version__ = "0.2.0"

_LAZY = {"Problem": "gaframe.evaluation", "Task": "gaframe.evaluation", "free_cores": "gaframe.evaluation",
         "evolve": "gaframe.api", "open_run": "gaframe.api", "load_policy": "gaframe.api",
         "make_engine": "gaframe.api", "Result": "gaframe.api", "use_plugin": "gaframe.registry"}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'gaframe' has no attribute {name!r}")


__all__ = [
    "ActionCodecSpec",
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
    "MutationSpec",
    "OperatorSpec",
    "PerceptionSpec",
    "PluginError",
    "Problem",
    "Result",
    "SelectionSpec",
    "TableLayout",
    "Task",
    "check_count",
    "evolve",
    "free_cores",
    "hookimpl",
    "load_policy",
    "make_engine",
    "numbered_lines",
    "one_scenario",
    "open_run",
    "read_data_file",
    "rollout",
    "scenario_names",
    "use_plugin",
]
