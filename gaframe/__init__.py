"""gaframe: a genetic algorithm learns game-AI controllers as perception-action lookup tables.

``import gaframe`` imports no plugin. A plugin needs only what is exported here.
"""

from gaframe.errors import GaframeError
from gaframe.hookspecs import hookimpl
from gaframe.rollout import Episode, Episodes, rollout
from gaframe.specs import (
    ActionCodecSpec,
    EngineSpec,
    EnvironmentSpec,
    EvaluatorSpec,
    FitnessSpec,
    OperatorSpec,
    PerceptionSpec,
    SelectionSpec,
)
from gaframe.table import TableLayout

__version__ = "0.1.0"

__all__ = [
    "ActionCodecSpec",
    "EngineSpec",
    "EnvironmentSpec",
    "Episode",
    "Episodes",
    "EvaluatorSpec",
    "FitnessSpec",
    "GaframeError",
    "OperatorSpec",
    "PerceptionSpec",
    "SelectionSpec",
    "TableLayout",
    "hookimpl",
    "rollout",
]
