"""RunConfig: from a TOML file plus command-line overrides, validated with clear errors.

A config file has the run's settings at the top level and component options
in ``[options.<kind>]`` tables::

    env = "vehicle"
    selection = "tournament"
    population = 100
    seed = 7

    [options.env]
    course = "oval,pillars"

    [options.selection]
    size = 3

On the command line the same options are ``--set course=oval,pillars`` (a bare
key belongs to the environment) and ``--set selection.size=3``.
"""

from __future__ import annotations

import dataclasses
import difflib
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import tomli_w

from gaframe.contract.errors import GaframeError

#: How episodes are played: the game's batch path where it declares one ("auto"), always it, or never.
ROLLOUTS = ("auto", "batch", "reference")

#: Kinds that take options through ``--set KIND.KEY=VALUE``; ``env`` is the default kind.
OPTION_KINDS = ("env", "perception", "codec", "fitness", "engine", "selection", "crossover",
                "mutation", "evaluator")


#: The engine and mutation rate of a run that names none, on a game that suggests none: the paper's.
DEFAULT_ENGINE = "gaframe-ga:generational"
DEFAULT_MUTATION = "gaframe-ga:bitflip"
DEFAULT_MUTATION_RATE = 0.05
DEFAULT_GENERATIONS = 100
#: What a built game may suggest for a run that leaves it unset (its ``suggested_settings``).
SUGGESTIBLE = ("engine", "mutation", "mutation_rate", "generations")


@dataclass(frozen=True)
class RunConfig:
    """Everything that determines a run. ``None`` means "the environment's default"."""

    env: str
    engine: str | None = None  # None: the game's suggestion (suggested_settings) where installed, else DEFAULT_ENGINE
    selection: str = "gaframe-selection:tournament"
    crossover: str = "gaframe-ga:one-point"
    mutation: str | None = None  # None: the game's suggestion with its suggested engine, else DEFAULT_MUTATION
    evaluator: str | None = None
    perception: str | None = None
    codec: str | None = None
    fitness: str | None = None
    population: int = 100
    generations: int | None = None  # None: the game's suggestion, else DEFAULT_GENERATIONS
    rounds: int = 1
    stagnation: int | None = None
    crossover_rate: float = 0.9
    mutation_rate: float | None = None  # None: the game's suggestion where it makes one, else DEFAULT_MUTATION_RATE
    elitism: int = 1
    series_length: int | None = None
    target: float = 1.0
    seed: int | None = None
    episodes: int = 1
    validation: int = 100
    rollout: str = "auto"
    max_steps: int = 1_000_000
    episode_seconds: float = 60.0
    options: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    #: experiment trackers, each with its options: ``{"mlflow": {"tracking_uri": ...}}`` (``[track.mlflow]``
    #: in a config file, ``--track mlflow`` on the command line); a list of names is taken as names without options
    track: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "track", tracks(self.track))
        self.validate()

    # -- validation ---------------------------------------------------------------------------
    def validate(self) -> None:
        def need_int(name: str, low: int) -> None:
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                raise GaframeError(f"{name.replace('_', '-')} must be an integer >= {low}, got {value!r}")

        def need_rate(name: str) -> None:
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0 <= value <= 1:
                raise GaframeError(f"{name.replace('_', '-')} must be a number in [0, 1], got {value!r}")

        if not isinstance(self.env, str) or not self.env:
            raise GaframeError("env must name an environment, e.g. env = \"vehicle\"")
        for name in ("selection", "crossover"):
            if not isinstance(getattr(self, name), str) or not getattr(self, name):
                raise GaframeError(f"{name} must be a component name, got {getattr(self, name)!r}")
        for name in ("engine", "mutation", "evaluator", "perception", "codec", "fitness"):
            value = getattr(self, name)
            if value is not None and (not isinstance(value, str) or not value):
                raise GaframeError(f"{name} must be a component name, got {value!r}")
        need_int("population", 2)
        if self.generations is not None:
            need_int("generations", 1)
        need_int("rounds", 1)
        if self.stagnation is not None:
            need_int("stagnation", 1)
        need_int("elitism", 0)
        need_int("episodes", 1)
        need_int("validation", 0)
        need_int("max_steps", 1)
        seconds = self.episode_seconds
        if isinstance(seconds, bool) or not isinstance(seconds, (int, float)) or not 0 <= seconds < float("inf"):
            raise GaframeError(f"episode-seconds must be a number >= 0 (0: no limit), got {seconds!r}")
        if self.rollout not in ROLLOUTS:
            raise GaframeError(_unknown("rollout", str(self.rollout), ROLLOUTS))
        if self.elitism >= self.population:
            raise GaframeError(
                f"elitism must be below the population ({self.population}), got {self.elitism}"
            )
        if self.series_length is not None:
            need_int("series_length", 1)
        if self.seed is not None:
            need_int("seed", 0)
        need_rate("crossover_rate")
        if self.mutation_rate is not None:
            need_rate("mutation_rate")
        need_rate("target")
        if not isinstance(self.options, Mapping):
            raise GaframeError("options must be a table of [options.<kind>] tables")
        for kind, values in self.options.items():
            if kind not in OPTION_KINDS:
                raise GaframeError(_unknown("option kind", kind, OPTION_KINDS))
            if not isinstance(values, Mapping):
                raise GaframeError(f"options.{kind} must be a table of KEY = VALUE")

    # -- building -----------------------------------------------------------------------------
    @classmethod
    def field_names(cls) -> list[str]:
        return [f.name for f in dataclasses.fields(cls)]

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any], where: str = "config") -> RunConfig:
        names = cls.field_names()
        for key in data:
            if key not in names:
                raise GaframeError(f"{where}: " + _unknown("key", key, names))
        if "env" not in data:
            raise GaframeError(f"{where}: no environment given: set env = \"NAME\" or pass --env NAME")
        options = {k: dict(v) if isinstance(v, Mapping) else v for k, v in dict(data.get("options", {})).items()}
        return cls(**{**data, "options": options})

    @classmethod
    def load(cls, path: str | Path) -> dict[str, Any]:
        """Read a TOML file into a plain mapping; errors name the file and line."""
        path = Path(path)
        try:
            text = path.read_text(encoding="utf-8")
        except FileNotFoundError:
            raise GaframeError(f"config file {str(path)!r} does not exist") from None
        except (OSError, UnicodeDecodeError) as exc:
            raise GaframeError(f"cannot read config file {str(path)!r}: {exc}") from None
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise GaframeError(f"{path}: not valid TOML: {exc}") from None
        return with_former_options(data)

    def resolved(self, registry: Any = None) -> RunConfig:
        """The configuration with every default filled in: the one place defaults are resolved.

        The environment's default perception, codec and fitness are named with its own
        distribution (``gaframe-vehicle:range5``), so another plugin registering the
        same bare name cannot change what a default run plays; a missing seed is drawn
        and recorded; the environment's default options sit under the user's. The
        evaluator is left to :class:`~gaframe.run.Run`, which picks the fastest for the
        built task (``gaframe.evaluation.default_evaluator``) when none is named.
        """
        import secrets

        from gaframe.runtime.registry import get_registry

        registry = registry or get_registry()
        item = registry.get("environment", self.env)
        spec = item.spec

        def own(kind: str, name: str) -> str:
            try:
                return registry.qualified(registry.get(kind, f"{item.provider.distribution}:{name}"))
            except GaframeError:
                pass
            if name.rpartition(":")[2] not in registry.names(kind):  # the game's default, and nobody registers it
                from gaframe.contract.specs import KINDS

                raise GaframeError(
                    f"environment {spec.name!r} ({item.provider}) names {kind} {name!r} as its default, but no "
                    f"installed plugin registers a {kind} of that name: register it in the game's "
                    f"{KINDS[kind]} hook (or install the distribution that does), or pass --{kind}")
            return name  # the game names another distribution's component

        user_env = dict(self.options.get("env", {}))
        return self.replace(
            perception=self.perception or own("perception", spec.perception),
            codec=self.codec or own("codec", spec.codec),
            fitness=self.fitness or own("fitness", spec.fitness),
            series_length=self.series_length or spec.series_length,
            seed=self.seed if self.seed is not None else secrets.randbelow(2**31),
            options={**self.options, "env": {**spec.options, **user_env}},
        )

    def with_tracks(self, names: Any = (), options: Mapping[str, Mapping[str, Any]] | None = None) -> RunConfig:
        """The configuration with these trackers added (``--track``), and their options (``--set track.NAME.KEY=V``)."""
        merged = {k: dict(v) for k, v in self.track.items()}
        for name, values in {**tracks(names), **dict(options or {})}.items():
            merged.setdefault(name, {}).update(values)
        return self.replace(track=merged)

    def replace(self, **changes: Any) -> RunConfig:
        return dataclasses.replace(self, **changes)

    def with_options(self, extra: Mapping[str, Mapping[str, Any]]) -> RunConfig:
        """The configuration with ``parse_sets``'s options merged in (its ``"track"`` into ``track``)."""
        merged = {k: dict(v) for k, v in self.options.items()}
        for kind, values in extra.items():
            if kind != "track":
                merged.setdefault(kind, {}).update(values)
        config = self.replace(options=merged)
        return config.with_tracks(options=extra["track"]) if "track" in extra else config

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for name in self.field_names():
            value = getattr(self, name)
            if name == "options":
                value = {k: dict(v) for k, v in value.items() if v}
            elif name == "track":
                value = {k: dict(v) for k, v in value.items()}
            if value is not None and value != {}:
                out[name] = value
        return out

    def to_toml(self) -> str:
        return tomli_w.dumps(self.to_dict())


def tracks(value: Any) -> dict[str, dict[str, Any]]:
    """The ``track`` setting as ``{name: {options}}``: from a name, a list of names or such a mapping."""
    if value is None or value == ():
        return {}
    if isinstance(value, str):
        value = [value]
    if isinstance(value, Mapping):
        items = list(value.items())
    elif isinstance(value, (list, tuple)):
        items = [(name, {}) for name in value]
    else:
        raise GaframeError(f"track must name trackers (track = [\"mlflow\"], or [track.mlflow] tables), got {value!r}")
    out: dict[str, dict[str, Any]] = {}
    for name, options in items:
        if not isinstance(name, str) or not name or "." in name:
            raise GaframeError(f"track: a tracker's name must be a non-empty string without '.', got {name!r}")
        if not isinstance(options, Mapping):
            raise GaframeError(f"track.{name} must be a table of KEY = VALUE, got {options!r}")
        out[name] = dict(options)
    return out


RECORDED = ("env", "seed", "perception", "codec", "fitness", "evaluator")  # what every run's config.toml names


def with_former_options(data: dict[str, Any]) -> dict[str, Any]:
    """A run's config.toml from before its game recorded an option: that option's value then.

    See ``EnvironmentSpec.former_options``; a file that is not a run's record, or that
    names the option, is returned as it is.
    """
    if not all(key in data for key in RECORDED) or not isinstance(data.get("options", {}), Mapping):
        return data
    from gaframe.runtime.registry import get_registry

    try:
        former = dict(getattr(get_registry().get("environment", data["env"]).spec, "former_options", {}))
    except (GaframeError, TypeError):
        return data  # an unknown game: Run says so in its own words
    options = dict(data.get("options", {}))
    env = options.get("env", {})
    missing = {k: v for k, v in former.items() if isinstance(env, Mapping) and k not in env}
    if not missing:
        return data
    return {**data, "options": {**options, "env": {**missing, **env}}}


def parse_sets(items: tuple[str, ...] | list[str]) -> dict[str, dict[str, Any]]:
    """``["course=oval", "selection.size=3"]`` -> ``{"env": {"course": "oval"}, "selection": {"size": 3}}``.

    Values are read as TOML values (``3``, ``0.5``, ``true``, ``"x"``); anything
    else is a string.
    """
    out: dict[str, dict[str, Any]] = {}
    for item in items:
        key, sep, raw = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise GaframeError(f"--set takes KEY=VALUE, got {item!r}")
        kind, dot, name = key.partition(".")
        if kind == "track" and dot:  # a tracker's option: track.mlflow.tracking_uri=URL
            tracker, dot, option = name.partition(".")
            if not tracker or not dot or not option:
                raise GaframeError(f"--set {item!r}: a tracker's option is track.NAME.KEY=VALUE")
            out.setdefault("track", {}).setdefault(tracker, {})[option] = parse_value(raw.strip())
            continue
        if not dot:
            kind, name = "env", key
        elif kind not in OPTION_KINDS:
            raise GaframeError(f"--set {item!r}: " + _unknown("option kind", kind, OPTION_KINDS))
        if not name:
            raise GaframeError(f"--set takes KEY=VALUE, got {item!r}")
        out.setdefault(kind, {})[name] = parse_value(raw.strip())
    return out


def parse_value(raw: str) -> Any:
    try:
        return tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        return raw


def _unknown(what: str, name: str, known: Any) -> str:
    known = sorted(known)
    close = difflib.get_close_matches(name, known, n=1)
    hint = f" Did you mean {close[0]!r}?" if close else ""
    return f"unknown {what} {name!r}.{hint} Known: {', '.join(known)}"
