"""Genomes -> fitness: the problem a run poses (:class:`Problem`) and the game built to play it (:class:`Task`).

A :class:`Problem` names its parts (environment, perception, codec, fitness
and their options), so it pickles as a few strings and any worker process
can build it from the installed plugins. A :class:`Task` is a built Problem.

Every individual of a generation meets the same episode seed (common random
numbers), so fitness depends only on the genome and the generation's seed,
never on which worker evaluated it. The evaluators are in
:mod:`gaframe.runtime.evaluators`.
"""

from __future__ import annotations

import dataclasses
import inspect
import os
import re
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping

import numpy as np

from gaframe.contract.checks import check_episodes, check_fitness, fitness_raised, raised
from gaframe.contract.episodes import Episode, Episodes
from gaframe.contract.errors import GaframeError, PluginError
from gaframe.contract.gamedata import scenario_names as names_of
from gaframe.contract.table import TableLayout
from gaframe.runtime.config import parse_value
from gaframe.runtime.rollout import alarm, rollout
from gaframe.runtime.seeds import episode_seed


#: The decoded tables a Task holds at once while it plays a population (see :meth:`Task.blocks`).
DECODE_BYTES = 64 * 2**20
#: The steps of the reference episode a run on the batch path plays after its first generation
#: (:meth:`Task.probe`): enough for a perception or codec that fails at once; 0.2-0.4 ms on the
#: built-in games, under 1% of their time to solve (benchmarks/probe.py).
PROBE_STEPS = 3


def expand_ranges(names: list[str]) -> list[str]:
    """``["generated:0-2", "oval"]`` -> ``["generated:0", "generated:1", "generated:2", "oval"]``."""
    out: list[str] = []
    for name in names:
        match = re.fullmatch(r"([A-Za-z_][\w-]*):(\d+)-(\d+)", name)
        if match is None:
            out.append(name)
            continue
        stem, low, high = match.group(1), int(match.group(2)), int(match.group(3))
        if high < low or high - low >= 1000:
            raise GaframeError(f"{name!r}: a range of seeds is {stem}:LOW-HIGH with LOW <= HIGH and at most "
                               f"1000 of them, e.g. {stem}:0-9")
        out.extend(f"{stem}:{i}" for i in range(low, high + 1))
    return out


@dataclass(frozen=True)
class Problem:
    """What to play, by component names and options; picklable.

    ``episodes`` is how many episodes, each with its own seed, make one evaluation of
    each scenario (their fitness is averaged); ``rollout`` is ``"auto"``, ``"batch"``
    or ``"reference"`` (see :class:`Task`). ``registry`` is the registry to build from
    in this process; it is not pickled, so a worker builds from its installed plugins.
    """

    env: str
    perception: str
    codec: str
    fitness: str
    series_length: int
    options: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    episodes: int = 1
    rollout: str = "auto"
    max_steps: int = 1_000_000
    episode_seconds: float = 60.0
    registry: Any = field(default=None, compare=False, repr=False)

    def __getstate__(self) -> dict[str, Any]:
        state = dict(self.__dict__)
        state["registry"] = None
        state.pop("_task", None)  # a built task stays in the process that built it
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)

    @classmethod
    def of(cls, config: Any, registry: Any = None) -> Problem:
        """The problem a resolved ``RunConfig`` poses."""
        return cls(env=config.env, perception=config.perception, codec=config.codec, fitness=config.fitness,
                   series_length=config.series_length, options=config.options, episodes=config.episodes,
                   rollout=config.rollout, max_steps=config.max_steps, episode_seconds=config.episode_seconds,
                   registry=registry)

    def component_options(self, kind: str) -> dict[str, Any]:
        return dict(self.options.get(kind, {}))

    def task(self) -> Task:
        """This problem's task, built once in this process and shared by whoever asks for it
        here: the run's own (its default-evaluator probe, the final replay, the validation) and
        the serial evaluator's, which play one after the other. An evaluator that plays from
        several threads at once calls :meth:`build` for a task of each thread's own."""
        task = self.__dict__.get("_task")
        if task is None:
            task = self.build()
            object.__setattr__(self, "_task", task)
        return task

    def build(self, registry: Any = None) -> Task:
        from gaframe.runtime.registry import get_registry

        registry = registry or self.registry or get_registry()
        labels = {kind: registry.label(kind, name) for kind, name in (
            ("environment", self.env), ("perception", self.perception), ("codec", self.codec),
            ("fitness", self.fitness))}
        env_item = registry.get("environment", self.env)
        envs, scenario_names, aggregate = self._environments(registry, env_item)
        env = envs[0]
        perception, codec, fitness = (self._component(registry, kind, env) for kind in ("perception", "codec", "fitness"))
        foreign = {kind: registry.get(kind, getattr(self, kind)).provider.distribution
                   for kind in ("perception", "codec", "fitness")}
        hints = {kind: (f" ({labels[kind]} comes from {dist}, the environment from "
                        f"{env_item.provider.distribution}: is it made for this game?)")
                 for kind, dist in foreign.items() if dist != env_item.provider.distribution}
        # deterministic, and played by the batch path, only if every scenario's game says so; a batch path
        # that computes each table's expected episode (batch_exact) gives a fitness as exact as a deterministic one
        fast = all([self._batch(e, perception, codec, env_item.spec, labels) for e in envs])
        exact = fast and all(getattr(e, "batch_exact", False) is True for e in envs)
        deterministic = exact or all(bool(getattr(e, "deterministic", env_item.spec.deterministic)) for e in envs)
        return Task(self, env, perception, codec, fitness, labels=labels, hints=hints,
                    deterministic=deterministic, fast=fast, exact=exact,
                    envs=envs, scenario_names=scenario_names, kernel_aggregate=aggregate)

    def _component(self, registry: Any, kind: str, env: Any) -> Any:
        """A perception, codec or fitness; a factory with a parameter ``env`` gets the built game.

        So a component can read what only the game knows (a Gymnasium game's observation
        and action spaces) without a second copy of the game's options.
        """
        name = getattr(self, kind)
        params = inspect.signature(registry.spec(kind, name).load()).parameters
        fixed = {"env": env} if "env" in params else {}
        return registry.create(kind, name, self.component_options(kind), **fixed)

    def _environments(self, registry: Any, item: Any) -> tuple[list[Any], list[str], str]:
        """The game, built once per scenario where its spec names a scenario option."""
        options = self.component_options("env")
        option = item.spec.scenario_option
        if not option:
            return [registry.create("environment", self.env, options)], [], ""
        aggregate = options.pop("aggregate", "mean")
        if aggregate not in ("mean", "min"):
            raise GaframeError(f"aggregate must be 'mean' or 'min', got {aggregate!r}")
        options.pop("test", None)  # the held-out scenarios: see held_out()
        if "train" in options:  # train= is another name for the scenario option
            options[option] = options.pop("train")
        default = inspect.signature(item.spec.load()).parameters.get(option)
        if option not in options:  # the factory's own default scenario
            if default is None or default.default is inspect.Parameter.empty:
                return [registry.create("environment", self.env, options)], [], aggregate
            options[option] = default.default
        value = options[option]
        names = expand_ranges([str(v) for v in value] if isinstance(value, (list, tuple))
                              else names_of(value, option))
        if not names:
            raise GaframeError(f"{option} must name at least one, e.g. {option}=NAME or {option}=A,B")
        # a scenario is named in text (A,B and NAME:0-9); an option that is not a string (size: int = 5)
        # gets each name as the value it reads as, 5 for "5"
        text = default is None or default.default is inspect.Parameter.empty or default.default is None \
            or isinstance(default.default, str)
        values = names if text else [parse_value(name) for name in names]
        return ([registry.create("environment", self.env, {**options, option: v}) for v in values],
                [f"{option} {name}" for name in names], aggregate)

    def held_out(self, registry: Any = None) -> Problem | None:
        """The problem of the held-out scenarios (env option ``test=``), or None without one.

        ``--set course=oval --set test=chicane,hairpin`` (``train=`` is another name for the
        game's scenario option): the elitist trains on the first and is scored on the second
        when the run ends (``result.json``'s ``test_fitness``); the test scenarios play no
        part in training. ``NAME:A-B`` names the seeds A..B of a game's generated scenarios
        (``map=generated:0-9``).
        """
        from gaframe.runtime.registry import get_registry

        env = self.component_options("env")
        if "test" not in env:
            return None
        registry = registry or self.registry or get_registry()
        option = registry.spec("environment", self.env).scenario_option
        if not option:
            raise GaframeError(f"{registry.label('environment', self.env)} names no scenario option (course, "
                               f"level, map): it has no scenarios to hold out with test=")
        test = env.pop("test")
        env.pop("train", None)
        return dataclasses.replace(self, options={**self.options, "env": {**env, option: test}})

    def _batch(self, env: Any, perception: Any, codec: Any, spec: Any, labels: dict[str, str]) -> bool:
        """Whether the game's batch path plays these components: its own declaration decides."""
        if not hasattr(env, "rollout_batch"):
            if self.rollout == "batch":
                raise GaframeError(f"{labels['environment']} has no batch path (rollout_batch); "
                                   f"use --rollout auto or reference")
            return False
        supports = getattr(env, "supports_batch", None)
        if self.rollout == "reference":
            if supports is not None and supports(perception, codec):
                from gaframe.runtime.registry import say_once

                say_once(f"{labels['environment']}: playing one episode at a time (--rollout reference); "
                         f"its batch path plays these components and is used otherwise")
            return False
        if supports is not None:
            try:
                fast = bool(supports(perception, codec))
            except Exception as exc:  # noqa: BLE001
                raise raised("environment", exc, " in supports_batch").named(labels["environment"]) from exc
        else:  # 0.1: the batch path was used with the game's own default perception and codec
            from gaframe.runtime.registry import deprecated

            deprecated(f"{labels['environment']}: rollout_batch without supports_batch(perception, codec) is "
                        f"deprecated since gaframe 0.2; the batch path is used only with the game's default "
                        f"perception and codec, without options")
            bare = lambda name: name.rpartition(":")[2]  # noqa: E731
            fast = (bare(self.perception) == spec.perception and bare(self.codec) == spec.codec
                    and not self.component_options("perception") and not self.component_options("codec"))
        if self.rollout == "batch" and not fast:
            why = getattr(env, "batch_refusal", None)  # the game may say why (what is missing)
            reason = why(perception, codec) if why is not None else ""
            reason = f": {reason}" if isinstance(reason, str) and reason else ""
            raise GaframeError(f"{labels['environment']}: its batch path does not play {labels['perception']} "
                               f"with {labels['codec']}{reason}; use --rollout auto or reference")
        return fast


@dataclass
class Task:
    """A built problem: live components, ready to play genomes.

    Every value a component hands back is checked as it arrives (see
    :mod:`gaframe.contract`) and a violation names the component: its name,
    distribution and version. ``fast`` says the game's batch path plays the
    population; ``exact`` that it computes each table's expected episode (the game's
    ``batch_exact``); ``path`` names the path for ``result.json``.
    """

    problem: Problem
    env: Any
    perception: Any
    codec: Any
    fitness: Any
    fast: bool = False
    labels: dict[str, str] = field(default_factory=dict)
    hints: dict[str, str] = field(default_factory=dict)
    deterministic: bool = True
    exact: bool = False
    envs: list[Any] = field(default_factory=list)
    scenario_names: list[str] = field(default_factory=list)
    kernel_aggregate: str = ""

    def __post_init__(self) -> None:
        n, k = getattr(self.perception, "n", None), getattr(self.codec, "k", None)
        for kind, value, attr in (("perception", n, "n"), ("codec", k, "k")):
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
                raise PluginError(kind, f"must have an integer attribute {attr!r} (its bits), got {value!r}",
                                  self.who(kind))
        try:
            self.layout = TableLayout(n=int(n), k=int(k), m=self.problem.series_length)  # type: ignore[arg-type]
        except GaframeError as exc:
            raise PluginError("perception", str(exc).removeprefix("table layout: "), self.who("perception")) from None
        names = list(getattr(self.codec, "names", []))
        if len(names) != 1 << self.layout.k:
            raise PluginError("codec", f"names {len(names)} actions; a {self.layout.k}-bit codec must name all "
                                       f"{1 << self.layout.k} codes", self.who("codec"))
        self.envs = self.envs or [self.env]
        self.kernel_scenarios = bool(self.kernel_aggregate)  # the spec names a scenario option
        if self.kernel_scenarios:
            self.scenarios, self.aggregate = len(self.envs), self.kernel_aggregate
        else:  # 0.1: the game holds its scenarios and says how to combine them
            self.scenarios = getattr(self.env, "scenarios", 1)
            if (isinstance(self.scenarios, bool) or not isinstance(self.scenarios, (int, np.integer))
                    or self.scenarios < 1):
                raise PluginError("environment", f"scenarios must be an integer >= 1, got {self.scenarios!r}",
                                  self.who("environment"))
            self.scenarios = int(self.scenarios)
            self.aggregate = getattr(self.env, "aggregate", "mean")
            if self.aggregate not in ("mean", "min"):
                raise PluginError("environment", f"aggregate must be 'mean' or 'min', got {self.aggregate!r}",
                                  self.who("environment"))
        self.episodes_per_scenario = int(self.problem.episodes)
        batch = getattr(self.env, "rollout_batch", None)
        # 0.1 batch paths take scenario=; a game of one scenario need not
        self._batch_takes_scenario = batch is not None and takes_keyword(batch, "scenario", unknown=True)
        self.path = "batch" if self.fast else "reference"

    def who(self, kind: str) -> str:
        return self.labels.get(kind, kind)

    def _named(self, exc: PluginError) -> PluginError:
        return exc.named(self.who(exc.kind), self.hints.get(exc.kind, "") if "raised" in exc.message else "")

    def seeds(self, seed: int) -> list[tuple[int, int]]:
        """(scenario, episode seed) of every episode one evaluation plays, scenario-major."""
        return [(s, episode_seed(seed, s, e)) for s in range(self.scenarios) for e in range(self.episodes_per_scenario)]

    def _on(self, scenario: int) -> tuple[Any, dict[str, Any] | None, dict[str, Any]]:
        """The environment that plays ``scenario``, its reset options and its batch keywords."""
        if self.kernel_scenarios:
            return self.envs[scenario], None, {}
        return self.env, {"scenario": scenario}, ({"scenario": scenario} if self._batch_takes_scenario else {})

    def scenario_name(self, scenario: int) -> str:
        """How reports name a scenario: the game's ``label`` for it, else ``"<option> <value>"``."""
        if self.kernel_scenarios:
            label = getattr(self.envs[scenario], "label", None)
            if isinstance(label, str) and label:
                return label
        if self.scenario_names:
            return self.scenario_names[scenario]
        name = getattr(self.env, "scenario_name", None)
        return name(scenario) if name is not None else f"scenario {scenario}"

    def _where(self, scenario: int, seed: int) -> dict[str, Any]:
        """Where an episode was played, for an error: its seed, and its scenario where there are several."""
        if self.scenarios > 1 or self.scenario_names or self.kernel_scenarios:
            return {"scenario": self.scenario_name(scenario), "seed": seed}
        return {"seed": seed}

    def episodes(self, tables: np.ndarray, seed: int, scenario: int, first: int = 0) -> Episodes:
        """One episode per table on ``scenario`` with reset seed ``seed``; ``first`` is the index of
        ``tables[0]`` in what the caller evaluates, so an error names the right genome."""
        env, options, batch = self._on(scenario)
        where = self._where(scenario, seed)
        seconds = self.problem.episode_seconds
        try:
            if self.fast:
                try:
                    with alarm(seconds * len(tables), "rollout_batch"):
                        episodes = env.rollout_batch(tables, seed=seed, **batch)
                except GaframeError:
                    raise
                except Exception as exc:  # noqa: BLE001
                    raise raised("environment", exc, " in rollout_batch") from exc
                check_episodes(episodes, len(tables), self.layout.entries)
                return episodes
            played = []
            for i, table in enumerate(tables):
                try:
                    with alarm(seconds, "a step"):
                        played.append(rollout(env, self.perception, table, self.codec, seed=seed, options=options,
                                              step_limit=self.problem.max_steps, time_limit=seconds))
                except PluginError as exc:
                    raise exc.at(genome=first + i) from exc.__cause__
            return Episodes.stack(played)
        except PluginError as exc:
            raise self._named(exc).at(**where) from exc.__cause__

    def draw(self, episodes: list[Episode], path: Any, genome: np.ndarray | None = None,
             seed: int | None = None) -> bool:
        """Draw one episode per scenario with the game's ``draw``; False when it has none.

        With the ``genome`` and the evaluation ``seed`` that played ``episodes``, a ``draw`` that takes a
        ``replay`` keyword gets ``replay(env, i)``: episode ``i`` played again, recorded, on ``env`` (an
        environment of the game's own making, one that renders, say), with the same table, seed and options.
        """
        draw = getattr(self.env, "draw", None)
        if draw is None:
            return False
        kwargs: dict[str, Any] = {"envs": self.envs} if self.kernel_scenarios else {}
        if genome is not None and seed is not None and takes_keyword(draw, "replay", unknown=False):
            kwargs["replay"] = self._replayer(genome, seed)
        try:
            draw(episodes, path, **kwargs)
        except (GaframeError, OSError):  # an OSError is the file's (a full disk), not the game's bug
            raise
        except Exception as exc:  # noqa: BLE001
            raise raised("environment", exc, " in draw").named(self.who("environment")) from exc
        if not os.path.exists(path) or not os.path.getsize(path):
            from gaframe.contract.errors import say_once

            say_once(f"{self.who('environment')}: draw(episodes, path) wrote nothing, so the run has no "
                     f"trajectory.png; it must write a PNG at path (gaframe.testing.check_environment checks it)")
            return False
        return True

    def _replayer(self, genome: np.ndarray, seed: int) -> Callable[[Any, int], Episode]:
        """``replay(env, i)``: the first episode of scenario ``i`` of the evaluation with ``seed``, on ``env``."""
        table = self.layout.decode(genome)
        seeds = self.seeds(seed)[::self.episodes_per_scenario]

        def replay(env: Any, index: int) -> Episode:
            scenario, s_seed = seeds[index]
            return rollout(env, self.perception, table, self.codec, seed=s_seed, options=self._on(scenario)[1],
                           record=True, step_limit=self.problem.max_steps, time_limit=self.problem.episode_seconds)

        return replay

    def score(self, episodes: Episodes) -> np.ndarray:
        try:
            with np.errstate(all="ignore"):  # a 0/0 is reported below as the fitness's NaN, not as numpy's warning
                values = self.fitness(episodes)
        except GaframeError:
            raise
        except Exception as exc:  # noqa: BLE001
            raise self._named(fitness_raised(exc, episodes)) from exc
        try:
            return check_fitness(values, len(episodes))
        except PluginError as exc:
            raise exc.named(self.who("fitness")) from None

    def evaluate(self, genomes: np.ndarray, seed: int, first: int = 0) -> np.ndarray:
        """Fitness of each genome: per scenario the mean over its episodes, then mean or min over scenarios.

        ``first`` is the index of ``genomes[0]`` in the caller's batch (an evaluator's chunk), for errors.
        """
        spans = self.blocks(len(genomes))
        if len(spans) > 1:  # a large population: decoded and played a block at a time, the same values
            return np.concatenate([self.evaluate(genomes[a:b], seed, first + a) for a, b in spans])
        tables = self.layout.decode(genomes)
        scores = np.stack([self.score(self.episodes(tables, s_seed, s, first)) for s, s_seed in self.seeds(seed)])
        return self.combine(scores)

    def blocks(self, count: int) -> list[tuple[int, int]]:
        """(start, stop) of the blocks a population of ``count`` is decoded in: each block's decoded tables
        (int64 codes, ``entries x m`` per table) take at most ``DECODE_BYTES``, so memory follows the block,
        not the population (100,000 tables of 8192 entries would be 6.5 GB decoded at once). Every table's
        episodes depend on its own table and the seed only, so the values do not depend on the blocks."""
        per = max(1, DECODE_BYTES // (self.layout.entries * self.layout.m * 8))
        return [(start, min(count, start + per)) for start in range(0, count, per)] or [(0, 0)]

    def outcome(self, genomes: np.ndarray, seed: int, wants: tuple[str, ...], first: int = 0) -> tuple[np.ndarray, Any]:
        """:meth:`evaluate`'s fitness and what the episodes showed besides it: an
        :class:`~gaframe.contract.outcome.Outcome` of what ``wants`` names, each the mean over the episodes."""
        from gaframe.contract.outcome import Outcome, check_behaviour, table_credit

        spans = self.blocks(len(genomes))
        if len(spans) > 1:
            parts = [self.outcome(genomes[a:b], seed, wants, first + a) for a, b in spans]
            return np.concatenate([p[0] for p in parts]), Outcome.concatenate([p[1] for p in parts])
        tables = self.layout.decode(genomes)
        scores, behaviours, usage, infos, credits = [], [], [], [], []
        names: tuple[str, ...] = ()
        for s, s_seed in self.seeds(seed):
            episodes = self.episodes(tables, s_seed, s, first)
            scores.append(self.score(episodes))
            if "behaviour" in wants:
                env = self._on(s)[0]
                describe = getattr(env, "behaviour", None)
                if describe is None:  # the kernel's default: the entries each episode read
                    behaviours.append(np.asarray(episodes.visited, dtype=np.float64))
                else:
                    values = self._asked(describe, episodes, "behaviour")
                    behaviours.append(check_behaviour(values, len(tables), self.who("environment")))
                    names = tuple(getattr(env, "behaviour_names", ()))
            if "usage" in wants:
                usage.append(np.asarray(episodes.visited, dtype=np.float64))
            if "credit" in wants:
                credits.append(self._credit(episodes, scores[-1], s))
            if "info" in wants:
                infos.append({k: np.asarray(v, dtype=np.float64) for k, v in episodes.info.items()
                              if np.asarray(v).dtype.kind in "biuf" and np.asarray(v).shape == (len(tables),)})
        mean = lambda parts: np.mean(np.stack(parts), axis=0) if parts else None  # noqa: E731
        keys = [k for k in (infos[0] if infos else {}) if all(k in part for part in infos)]
        return self.combine(np.stack(scores)), Outcome(
            behaviour=mean(behaviours), usage=mean(usage),
            info={k: np.mean([part[k] for part in infos], axis=0) for k in keys}, behaviour_names=names,
            credit=table_credit(credits) if credits else None)

    def _asked(self, hook: Any, episodes: Any, name: str) -> Any:
        """What a game's ``behaviour`` or ``credit`` says of a batch of episodes; an exception it raises is the
        game's, named ("raised ... in credit")."""
        try:
            return hook(episodes)
        except GaframeError:
            raise
        except Exception as exc:  # noqa: BLE001
            raise raised("environment", exc, f" in {name}").named(self.who("environment")) from exc

    def _credit(self, episodes: Any, scores: np.ndarray, scenario: int) -> np.ndarray:
        """(N, entries): each episode's credit of each entry, the game's ``credit(episodes)`` where it has one
        (on the scenario's environment) unless it returns None, else the episode's fitness where it read the
        entry."""
        from gaframe.contract.outcome import check_credit, episode_credit

        env = self._on(scenario)[0]
        give = getattr(env, "credit", None)
        if give is None:
            return episode_credit(scores, episodes.visited)
        values = self._asked(give, episodes, "credit")
        if values is None:  # the game knows no more for these episodes than the kernel does
            return episode_credit(scores, episodes.visited)
        return check_credit(values, len(episodes), self.layout.entries, self.who("environment"))

    def scenario_scores(self, genomes: np.ndarray, seed: int) -> np.ndarray:
        """(scenarios, N): each genome's fitness on each scenario, the mean over its episodes, played as
        :meth:`evaluate` plays them (the game's batch path where it has one), not recorded step by step."""
        tables = self.layout.decode(genomes)
        scores = np.stack([self.score(self.episodes(tables, s_seed, s)) for s, s_seed in self.seeds(seed)])
        return scores.reshape(self.scenarios, self.episodes_per_scenario, len(genomes)).mean(axis=1)

    def combine(self, scores: np.ndarray) -> np.ndarray:
        """(scenarios x episodes, ...) fitness, scenario-major -> one per genome."""
        per_scenario = scores.reshape(self.scenarios, self.episodes_per_scenario, *scores.shape[1:]).mean(axis=1)
        return per_scenario.mean(axis=0) if self.aggregate == "mean" else per_scenario.min(axis=0)

    def probe(self, genome: np.ndarray, seed: int, steps: int = PROBE_STEPS) -> None:
        """The first ``steps`` steps of one reference episode with ``genome``, on the first episode an
        evaluation with ``seed`` plays. On the batch path the run's perception and codec are otherwise first
        called when the elitist is replayed at the end; this calls them, checked, after the first
        generation, so a bug in either stops the run then."""
        table = self.layout.decode(genome)
        scenario, s_seed = self.seeds(seed)[0]
        env, options, _ = self._on(scenario)
        seconds = self.problem.episode_seconds
        try:
            with alarm(seconds, "a step"):
                rollout(env, self.perception, table, self.codec, seed=s_seed, options=options, max_steps=steps,
                        time_limit=seconds)
        except PluginError as exc:
            raise self._named(exc).at(**self._where(scenario, s_seed)) from exc.__cause__

    def play(self, genome: np.ndarray, seed: int) -> list[Episode]:
        """Replay one genome on every episode of an evaluation, recording each step (for plots and reports)."""
        table = self.layout.decode(genome)
        played, seconds = [], self.problem.episode_seconds
        for s, s_seed in self.seeds(seed):
            try:
                with alarm(seconds, "a step"):
                    played.append(rollout(self._on(s)[0], self.perception, table, self.codec, seed=s_seed,
                                          options=self._on(s)[1], record=True,
                                          step_limit=self.problem.max_steps, time_limit=seconds))
            except PluginError as exc:
                raise self._named(exc).at(**self._where(s, s_seed)) from exc.__cause__
        return played

    def scenario_fitness(self, episodes: list[Episode]) -> list[float]:
        """One fitness per scenario of one evaluation's episodes (as :meth:`play` returns them): the mean over its episodes."""
        values = self.score(Episodes.stack(episodes))
        return values.reshape(self.scenarios, self.episodes_per_scenario).mean(axis=1).tolist()

    def fitness_of(self, episodes: list[Episode]) -> float:
        """The fitness of one evaluation's episodes: its scenarios' combined by mean or min."""
        per_scenario = self.scenario_fitness(episodes)
        return float(np.mean(per_scenario) if self.aggregate == "mean" else np.min(per_scenario))


def takes_keyword(function: Any, name: str, *, unknown: bool) -> bool:
    """Whether ``function`` takes the keyword ``name`` (or any keyword); ``unknown`` where its signature
    cannot be read (a builtin)."""
    try:
        params = inspect.signature(function).parameters
    except (TypeError, ValueError):
        return unknown
    return name in params or any(p.kind is p.VAR_KEYWORD for p in params.values())
