"""Frozen dataclasses that the registry hooks yield.

A spec names its factory lazily as ``"module:attr"`` so that listing plugins
imports no game. ``gaframe plugins`` shows ``summary``.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Literal, Mapping

from gaframe.contract.errors import GaframeError


def _frozen(options: Mapping[str, Any] | None) -> Mapping[str, Any]:
    return MappingProxyType(dict(options or {}))


@dataclass(frozen=True)
class ComponentSpec:
    """What every spec has: a name a user types, a lazy factory and a summary."""

    name: str
    factory: str
    summary: str = ""

    kind = "component"

    def __post_init__(self) -> None:
        if not self.name or not isinstance(self.name, str) or ":" in self.name:
            raise ValueError(f"a {self.kind} spec needs a non-empty name without ':', got {self.name!r}")
        if not isinstance(self.factory, str) or ":" not in self.factory:
            raise ValueError(
                f"{self.kind} {self.name!r}: factory must be 'module:attr', got {self.factory!r}"
            )

    def load(self) -> Any:
        """Import and return the factory this spec names."""
        module_name, _, attr = self.factory.partition(":")
        try:
            obj: Any = importlib.import_module(module_name)
            for part in attr.split("."):
                obj = getattr(obj, part)
        except (ImportError, AttributeError) as exc:
            raise GaframeError(
                f"{self.kind} {self.name!r}: cannot load factory {self.factory!r} ({exc})"
            ) from exc
        return obj


@dataclass(frozen=True)
class EnvironmentSpec(ComponentSpec):
    """A game. ``perception``, ``codec`` and ``fitness`` name its default components.

    ``series_length`` is the default action-series length m; ``deterministic``
    says an episode does not depend on its seed, so a genome's fitness may be
    cached and re-used (a game whose determinism depends on its options says
    so with a ``deterministic`` attribute on the built environment, which wins).

    ``scenario_option`` names the option that picks a scenario (``"course"``): the
    kernel splits its value (``"oval,pillars"`` or a TOML list) into scenarios, builds
    the game once per scenario, and combines their fitness by the kernel's own
    ``aggregate`` option (``mean`` or ``min``). The game itself knows one scenario.

    ``options`` are the game's default options; a run records them in its config.toml.
    ``former_options`` keeps old records meaning what they meant when a default changes:
    the value an option had when a config.toml written by a run (one naming ``seed``,
    ``perception``, ``codec``, ``fitness`` and ``evaluator``) left it out, before the game
    recorded it (the vehicle's ``{"course": "oval"}``; its default is now ``pillars``).
    """

    perception: str = ""
    codec: str = ""
    fitness: str = ""
    series_length: int = 1
    deterministic: bool = True
    options: Mapping[str, Any] = field(default_factory=dict)
    scenario_option: str = ""
    former_options: Mapping[str, Any] = field(default_factory=dict)

    kind = "environment"

    def __post_init__(self) -> None:
        super().__post_init__()
        for what in ("perception", "codec", "fitness"):
            if not getattr(self, what):
                raise ValueError(f"environment {self.name!r} must name a default {what}")
        if self.series_length < 1:
            raise ValueError(f"environment {self.name!r}: series_length must be >= 1")
        object.__setattr__(self, "options", _frozen(self.options))
        object.__setattr__(self, "former_options", _frozen(self.former_options))


@dataclass(frozen=True)
class GameComponentSpec(ComponentSpec):
    """A perception, codec or fitness: ``environments`` names the games it is made for.

    Empty means any game. A run that pairs it with another game is refused before it
    starts, in one line, instead of failing inside an episode on an observation it
    cannot read.
    """

    environments: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        super().__post_init__()
        if isinstance(self.environments, str):
            object.__setattr__(self, "environments", (self.environments,))
        object.__setattr__(self, "environments", tuple(self.environments))


@dataclass(frozen=True)
class PerceptionSpec(GameComponentSpec):
    """Observation -> n-bit code."""

    kind = "perception"


@dataclass(frozen=True)
class ActionCodecSpec(GameComponentSpec):
    """k-bit code -> action, with a name for every code."""

    kind = "codec"


@dataclass(frozen=True)
class FitnessSpec(GameComponentSpec):
    """Finished episodes -> fitness in [0, 1]."""

    kind = "fitness"


@dataclass(frozen=True)
class EngineSpec(ComponentSpec):
    """An ask/tell search engine over a population of bit genomes."""

    kind = "engine"


@dataclass(frozen=True)
class SelectionSpec(ComponentSpec):
    """Fitness array -> parent indices."""

    kind = "selection"


@dataclass(frozen=True)
class OperatorSpec(ComponentSpec):
    """A variation operator: ``operator`` is ``"crossover"`` or ``"mutation"``."""

    operator: Literal["crossover", "mutation"] = "crossover"

    @property
    def kind(self) -> str:  # type: ignore[override]
        return self.operator

    def __post_init__(self) -> None:
        if self.operator not in ("crossover", "mutation"):
            raise ValueError(
                f"operator {self.name!r}: operator must be 'crossover' or 'mutation', "
                f"got {self.operator!r}"
            )
        super().__post_init__()


@dataclass(frozen=True)
class CrossoverSpec(OperatorSpec):
    """Two parent arrays -> a boolean swap mask (``gaframe_crossovers``)."""

    operator: Literal["crossover", "mutation"] = "crossover"


@dataclass(frozen=True)
class MutationSpec(OperatorSpec):
    """A bit array -> a mutated copy (``gaframe_mutations``)."""

    operator: Literal["crossover", "mutation"] = "mutation"


@dataclass(frozen=True)
class EvaluatorSpec(ComponentSpec):
    """Genomes -> fitness: serially, in processes, on a cluster."""

    kind = "evaluator"


@dataclass(frozen=True)
class TrackerSpec(ComponentSpec):
    """An experiment tracker (``--track``): a run's parameters, metrics and files sent elsewhere.

    Opt-in: an installed tracker logs only for a run that names it (``--track NAME``, ``[track.NAME]``
    in the config, ``gaframe.evolve(..., track=NAME)``).
    """

    kind = "tracker"


#: The kinds a user picks by name, in display order, with the hook that yields them.
KINDS: dict[str, str] = {
    "environment": "gaframe_environments",
    "perception": "gaframe_perceptions",
    "codec": "gaframe_action_codecs",
    "fitness": "gaframe_fitness_functions",
    "engine": "gaframe_engines",
    "selection": "gaframe_selection_schemes",
    "crossover": "gaframe_crossovers",
    "mutation": "gaframe_mutations",
    "evaluator": "gaframe_evaluators",
    "tracker": "gaframe_trackers",
}

SPEC_TYPES: dict[str, type[ComponentSpec]] = {
    "gaframe_environments": EnvironmentSpec,
    "gaframe_perceptions": PerceptionSpec,
    "gaframe_action_codecs": ActionCodecSpec,
    "gaframe_fitness_functions": FitnessSpec,
    "gaframe_engines": EngineSpec,
    "gaframe_selection_schemes": SelectionSpec,
    "gaframe_crossovers": CrossoverSpec,
    "gaframe_mutations": MutationSpec,
    "gaframe_variation_operators": OperatorSpec,  # 0.1: both kinds in one hook, deprecated
    "gaframe_evaluators": EvaluatorSpec,
    "gaframe_trackers": TrackerSpec,
}

#: Hooks of 0.1 that still work, with what replaces them.
DEPRECATED_HOOKS: dict[str, str] = {
    "gaframe_variation_operators": "gaframe_crossovers and gaframe_mutations",
}
