"""Any registered Gymnasium environment as a gaframe game.

``GymEnv(id=..., max_steps=0, vector="auto", **kwargs)`` makes ``gymnasium.make(id,
**kwargs)`` and plays it with Gymnasium's own signatures, passing each episode's seed to
``reset``. Its own options are ``id``, ``max_steps`` and ``vector``; every other option
goes to ``gymnasium.make`` (so ``is_slippery=false`` reaches FrozenLake). A mistake in
either (an unknown id, an option neither takes) is one :class:`gaframe.GaframeError` line.

The step cap: the environment's own TimeLimit (``max_episode_steps`` of its spec, or the
one given to ``make``), further capped by ``max_steps`` when that is > 0; an environment
without a TimeLimit (CliffWalking) stops after ``DEFAULT_CAP`` steps unless ``max_steps``
says otherwise. A capped episode is truncated.

The batch path (``supports_batch`` / ``rollout_batch``) plays the whole population in
lockstep through the environment's own vector form (``gymnasium.make_vec`` with its
``vector_entry_point``), starting every copy from the state the single environment
reaches with the same seed, so it gives the reference path's episodes exactly.
``vector=auto`` uses it where ``benchmarks/gymnasium.py`` measured it faster
(``VECTOR_FASTER``, for at least ``VECTOR_MIN_TABLES`` tables at once; fewer are played
one at a time inside ``rollout_batch``), ``on`` wherever it exists, ``off`` never.

The exact path (``exact="auto"``, the default): where the environment publishes its
transition table (the toy-text grids: FrozenLake, CliffWalking, Taxi; ``mdp.py``) the batch
path computes every table's episode distribution instead of sampling one episode: each
``Episodes`` row then holds the expectation (the mean return, the rounded mean length,
``terminated`` where the probability of ending is at least one half, and the columns ``goal``
and ``ended``: the probabilities of ending at the goal and of ending at all). The bridge says
so with ``batch_exact``, and the kernel treats the fitness as exact: cached, never held to
held-out seeds, ``solved_on = "exact"`` in ``result.json``. ``exact=off`` samples episodes
as before; ``--rollout reference`` plays them one at a time.
"""

from __future__ import annotations

import difflib
import inspect
import os
import re
from typing import Any, Callable

import numpy as np

from gaframe import Episodes, GaframeError, PluginError

from gaframe_gymnasium.mdp import KnownMDP, has_transition_table
from gaframe_gymnasium.tree import is_minigrid, is_static
from gaframe_gymnasium.known import DETERMINISTIC_IDS, DETERMINISTIC_UNLESS_SLIPPERY, family as family_of
from gaframe_gymnasium.picture import GRIDS

#: Steps an episode may last when the environment has no TimeLimit and max_steps is 0.
DEFAULT_CAP = 200
BRIDGE_OPTIONS = ("id", "max_steps", "vector", "exact")
#: The bridge's own option that caps an episode: named in the kernel's --max-steps hint.
CAP_OPTION = "max_steps"
MAKE_OPTIONS = ("max_episode_steps", "disable_env_checker")
#: The engine a run on the exact path plays when it names none (``suggested_settings``): policy switching on the
#: exact values of each state, with each entry redrawn at SPARSE_RATE (docs/sparse.md measures the choice).
SPARSE_ENGINE = "gaframe-novelty:credit"
SPARSE_MUTATION = "gaframe-ga:entry"
SPARSE_RATE = 0.02
#: ... and its generation limit: a sparse reward takes more than the paper's 100 (docs/sparse.md).
SPARSE_GENERATIONS = 1000


def observation_space_n(space: Any) -> int | None:
    """A Discrete observation space's size (a toy-text grid's states), else None."""
    n = getattr(space, "n", None)
    return int(n) if type(space).__name__ == "Discrete" and n is not None else None


def _sync_cartpole(vector: Any, single: Any, count: int) -> None:
    """Every copy of CartPole's vector form starts in the single environment's state."""
    vector.unwrapped.state = np.repeat(np.asarray(single.unwrapped.state, dtype=np.float64)[:, None], count, axis=1)


#: Families whose vector form the bridge can start from the single environment's state,
#: so that the batch path plays the reference path's episodes.
VECTOR_SYNC = {"CartPole": _sync_cartpole}
#: Of those, where the lockstep path measured faster than one environment at a time
#: (benchmarks/README.md, "Gymnasium"): what vector=auto uses.
VECTOR_FASTER = ("CartPole",)
#: Below this many tables one environment at a time measured faster (a lockstep step costs
#: about as much for 10 copies as for 100, and lasts as long as the longest episode).
VECTOR_MIN_TABLES = 50


def _others_options() -> dict[str, list[str]]:
    """The options of this distribution's fitness functions and perception, read from their factories, for a
    hint when one is given as the game's."""
    from gaframe_gymnasium.fitness import NormalizedReturn, Success
    from gaframe_gymnasium.spaces import GymAuto

    def taken(*factories: Any) -> list[str]:
        return [p for f in factories for p in inspect.signature(f).parameters if p != "env"]

    return {"fitness": taken(NormalizedReturn, Success), "perception": taken(GymAuto)}


def _shown_value(value: Any) -> str:
    """A value for a message: its repr, cut short, and its type."""
    text = repr(value)
    return f"{text[:60] + '...' if len(text) > 60 else text} ({type(value).__name__})"


def _one_line(exc: BaseException) -> str:
    return re.sub(r"\s+", " ", f"{type(exc).__name__}: {exc}").strip()


class GymEnv:
    """A Gymnasium environment played by gaframe (see the module's docstring)."""

    cap_option = CAP_OPTION  # the kernel's --max-steps hint names it

    def __init__(self, id: str = "CartPole-v1", max_steps: int = 0, vector: str = "auto", exact: str = "auto",
                 **kwargs: Any) -> None:
        import gymnasium

        if not isinstance(id, str) or not id:
            raise GaframeError(f"environment 'gym': id must name a registered Gymnasium environment, got {id!r}")
        if isinstance(max_steps, bool) or not isinstance(max_steps, int) or max_steps < 0:
            raise GaframeError(f"environment 'gym': max_steps must be an integer >= 0 (0: the environment's own "
                               f"limit), got {max_steps!r}")
        if vector not in ("auto", "on", "off"):
            raise GaframeError(f"environment 'gym': vector must be 'auto', 'on' or 'off', got {vector!r}")
        if exact not in ("auto", "on", "off"):
            raise GaframeError(f"environment 'gym': exact must be 'auto', 'on' or 'off', got {exact!r}")
        self.id, self.max_steps, self.vector, self.kwargs = id, max_steps, vector, dict(kwargs)
        self.exact = exact
        self.family = family_of(id)
        spec = self._spec(gymnasium, id)
        self._check_kwargs(spec, kwargs)
        try:
            self.env = gymnasium.make(id, **kwargs)
        except Exception as exc:  # noqa: BLE001 - gymnasium's own error, as one line
            hints = [f". Did you mean {close[0]!r} (the bridge's option)?" for key in kwargs if key in str(exc)
                     for close in [difflib.get_close_matches(key, BRIDGE_OPTIONS, n=1)] if close]
            raise GaframeError(f"environment 'gym': gymnasium.make({id!r}, {self._shown(kwargs)}) failed: "
                               f"{_one_line(exc)}{''.join(hints[:1])}") from None
        self.spec = self.env.spec
        self.observation_space = self.env.observation_space
        self.action_space = self.env.action_space
        self.unwrapped = self.env.unwrapped
        limit = self.spec.max_episode_steps if self.spec is not None else None
        caps = [c for c in (limit, max_steps or None) if c]
        self.cap = min(caps) if caps else DEFAULT_CAP
        self.label = f"gym {id}"
        self.deterministic = self._deterministic()
        self._vector_env: Any = None
        self._vector_count = 0
        self._perception: Any = None  # what supports_batch last said yes to: rollout_batch plays it
        self._codec: Any = None
        self._vector_kwargs = self._vector_options(spec)
        if vector == "on" and self._vector_kwargs is None:
            raise GaframeError(f"environment 'gym': vector=on, but {id} has no vector form the bridge plays in "
                               f"lockstep (it does for: {', '.join(sorted(VECTOR_SYNC))}); use vector=auto or off")
        self._mdp = KnownMDP(self.unwrapped, self.cap) if exact != "off" and has_transition_table(
            self.unwrapped) else None
        if exact == "on" and self._mdp is None:
            raise GaframeError(f"environment 'gym': exact=on, but {id} publishes no transition table (unwrapped.P "
                               f"and initial_state_distrib, as the toy-text environments do); use exact=auto or off")
        self._exact_codes: np.ndarray | None = None  # the perception's code of every state, once the exact path plays
        self._trees: Any = None  # a static MiniGrid's episode trees (tree.py), once its batch path plays
        self._remaining: Any = None  # MiniGrid: the moves left to the goal, in each step's info
        self._start_remaining = float("inf")
        if is_minigrid(id):
            from gaframe_gymnasium.minigrid import Remaining

            self._remaining = Remaining()
        self._played: tuple[Any, ...] | None = None  # the last exact episodes, for credit()
        self.t = 0
        self._grid = self.family in GRIDS and isinstance(observation_space_n(self.observation_space), int)
        if self._grid:  # a toy-text grid: each step's info holds the state, and the run draws the path
            self.draw = self._draw_paths
        self._made_with = {"id": id, "max_steps": max_steps, **kwargs}

    def _draw_paths(self, episodes: list[Any], path: Any, envs: list[Any] | None = None) -> None:
        """The elitist's path on the grid, one panel per scenario (``picture.py``)."""
        from gaframe_gymnasium.picture import draw_paths

        draw_paths(self, episodes, path, envs)

    def draw(self, episodes: list[Any], path: Any, envs: list[Any] | None = None,
             replay: Callable[[Any, int], Any] | None = None) -> None:
        """The return over each episode of the elitist and, for an environment that renders ``rgb_array``
        frames, each episode's first and last frame, played again on a copy made to render
        (``picture.draw_returns``; the toy-text grids draw their map instead)."""
        from gaframe_gymnasium.picture import draw_returns

        frames, why = self._frames(len(episodes), replay)
        draw_returns(f"{self.label}" + (f" ({why})" if why else ""), episodes, path, frames)

    def _frames(self, count: int, replay: Callable[[Any, int], Any] | None) -> tuple[list[Any] | None, str]:
        """(first, last) frame of each of ``count`` episodes, and why there are none when there are none."""
        modes = (getattr(self.env, "metadata", None) or {}).get("render_modes") or []
        if replay is None or "rgb_array" not in modes:
            return None, ""
        try:
            import pygame  # noqa: F401 - Gymnasium's renderers draw with it
        except ImportError:
            return None, "no frames: pip install 'gaframe-gymnasium[render]' for pygame"
        os.environ.setdefault("SDL_VIDEODRIVER", "dummy")  # rgb_array needs no display
        try:
            viewer = GymEnv(**{**self._made_with, "render_mode": "rgb_array", "vector": "off", "exact": "off"})
        except Exception as exc:  # noqa: BLE001 - the picture goes without frames, and says why
            return None, f"no frames: {_one_line(exc)}"[:120]
        grab = _FirstFrame(viewer)
        pairs = []
        try:
            for index in range(count):
                replay(grab, index)
                pairs.append((grab.first, viewer.env.render()))
        except GaframeError:  # the elitist's own episode failed again: the run's error, as any replay's
            raise
        except Exception as exc:  # noqa: BLE001 - a renderer's failure costs the frames, not the run
            return None, f"no frames: {_one_line(exc)}"[:120]
        finally:
            viewer.env.close()
        return pairs, ""

    # -- building ----------------------------------------------------------------------------
    @staticmethod
    def _spec(gymnasium: Any, id: str) -> Any:
        import importlib

        module, sep, name = id.rpartition(":")
        if sep:  # "mymodule:MyWorld-v0", as gymnasium.make takes it: the module registers the id when imported
            try:
                importlib.import_module(module)
            except Exception as exc:  # noqa: BLE001 - the user's module: one line, what it raised
                raise GaframeError(f"environment 'gym': id {id!r} names the module {module!r}, which cannot be "
                                   f"imported ({_one_line(exc)}); it must be on sys.path "
                                   f"(PYTHONPATH=. for a module beside you)") from None
            id = name
        if id.startswith("MiniGrid-") and id not in gymnasium.registry:
            try:
                importlib.import_module("minigrid")  # registers the MiniGrid environments
            except ImportError:
                raise GaframeError(f"environment 'gym': {id} is a MiniGrid environment and the minigrid package "
                                   f"is not installed: pip install minigrid") from None
        try:
            return gymnasium.spec(id)
        except Exception as exc:  # noqa: BLE001
            known = list(gymnasium.registry)
            close = difflib.get_close_matches(id, known, n=1, cutoff=0.6)
            hint = f" Did you mean {close[0]!r}?" if close else ""
            raise GaframeError(f"environment 'gym': Gymnasium has no environment {id!r} ({_one_line(exc)}).{hint} "
                               f"`python -c \"import gymnasium; gymnasium.pprint_registry()\"` lists them") from None

    def _check_kwargs(self, spec: Any, kwargs: dict[str, Any]) -> None:
        """An option neither the bridge nor the environment takes, refused before make."""
        accepted = self._env_parameters(spec)
        if accepted is None:
            return
        for key in kwargs:
            if key in accepted or key in MAKE_OPTIONS:
                continue
            choices = [*BRIDGE_OPTIONS, *accepted, *MAKE_OPTIONS]
            close = difflib.get_close_matches(key, choices, n=1)
            hint = f" Did you mean {close[0]!r}?" if close else ""
            owner = next((kind for kind, keys in _others_options().items() if key in keys), None)
            if owner:  # another component's option, given as the game's
                hint = (f" {key!r} is the {owner}'s option: --set {owner}.{key}=VALUE (from Python: "
                        f"options={{{owner!r}: {{{key!r}: VALUE}}}}).")
            raise GaframeError(f"environment 'gym' has no option {key!r} and {self.id} takes none of that name.{hint} "
                               f"The bridge's options: {', '.join(BRIDGE_OPTIONS)}; {self.id}'s: "
                               f"{', '.join(accepted) or 'none'}; gymnasium.make's: {', '.join(MAKE_OPTIONS)}")

    @staticmethod
    def _env_parameters(spec: Any) -> list[str] | None:
        """The keyword arguments the environment's constructor takes, or None if it takes any."""
        entry = spec.entry_point
        try:
            if isinstance(entry, str):
                module, _, attr = entry.partition(":")
                import importlib

                entry = getattr(importlib.import_module(module), attr)
            params = inspect.signature(entry).parameters.values()
        except Exception:  # noqa: BLE001 - make() will say what is wrong
            return None
        if any(p.kind is p.VAR_KEYWORD for p in params):
            return None
        return [p.name for p in params if p.kind in (p.KEYWORD_ONLY, p.POSITIONAL_OR_KEYWORD) and p.name != "self"]

    @staticmethod
    def _shown(kwargs: dict[str, Any]) -> str:
        return ", ".join(f"{k}={v!r}" for k, v in kwargs.items()) or "no options"

    def _deterministic(self) -> bool:
        """True only where the episode is known not to depend on the seed (the tests check each)."""
        if self.id in DETERMINISTIC_IDS:
            return True
        if self.family in DETERMINISTIC_UNLESS_SLIPPERY:
            kwargs = dict(self.spec.kwargs) if self.spec is not None else {}
            if "is_slippery" not in kwargs:
                params = inspect.signature(type(self.unwrapped).__init__).parameters
                default = params.get("is_slippery")
                kwargs["is_slippery"] = default.default if default is not None else True
            return not kwargs["is_slippery"]
        return False

    def _vector_options(self, spec: Any) -> dict[str, Any] | None:
        """The keyword arguments for the vector form, or None where the bridge cannot use one."""
        if self.family not in VECTOR_SYNC or spec.vector_entry_point is None:
            return None
        entry = spec.vector_entry_point
        try:
            if isinstance(entry, str):
                import importlib

                module, _, attr = entry.partition(":")
                entry = getattr(importlib.import_module(module), attr)
            params = inspect.signature(entry).parameters
        except Exception:  # noqa: BLE001
            return None
        own = {k: v for k, v in self.kwargs.items() if k not in MAKE_OPTIONS}
        if any(k not in params for k in own):
            return None  # an option only the single environment takes: play one at a time
        return {**own, "max_episode_steps": self.cap + 1}  # the bridge caps the episode itself

    def scenario_name(self, scenario: int) -> str:
        """How reports name the one scenario: ``gym CartPole-v1``."""
        return self.label

    # -- playing -----------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: Any = None) -> tuple[Any, dict[str, Any]]:
        out = self.env.reset(seed=seed)
        if type(out) is not tuple or len(out) != 2 or not isinstance(out[1], dict):
            raise PluginError("environment", f"{self.id}'s reset() returned {_shown_value(out)}, not (observation, "
                                             f"info dict), Gymnasium's API since 0.26 (old gym returned the "
                                             f"observation alone)")
        observation = out[0]
        self.t = 0
        if self._grid:
            return observation, {"last_reward": 0.0, "state": int(observation)}
        if self._remaining is not None:
            self._start_remaining = self._remaining(self.unwrapped)
            return observation, {"last_reward": 0.0, "remaining": self._start_remaining,
                                 "start_remaining": self._start_remaining}
        return observation, {"last_reward": 0.0}

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        try:
            out = self.env.step(action)
        except (TypeError, ValueError) as exc:  # a Gymnasium wrapper unpacking the env's old-style 4-tuple
            if "unpack" not in str(exc):
                raise
            raise PluginError("environment", f"{self.id}'s step() does not return (observation, reward, "
                                             f"terminated, truncated, info), Gymnasium's API since 0.26 (old "
                                             f"gym's was (obs, reward, done, info)): {_one_line(exc)}") from exc
        if type(out) is not tuple or len(out) != 5:
            raise PluginError("environment", f"{self.id}'s step() returned {_shown_value(out)}, not (observation, "
                                             f"reward, terminated, truncated, info), Gymnasium's API since 0.26 "
                                             f"(old gym's was (obs, reward, done, info))")
        observation, reward, terminated, truncated, _ = out
        self.t += 1
        reward = float(reward)
        info = {"last_reward": reward, "state": int(observation)} if self._grid else {"last_reward": reward}
        if self._remaining is not None:  # MiniGrid: how far the goal still is (minigrid-progress)
            info["remaining"] = self._remaining(self.unwrapped)
            info["start_remaining"] = self._start_remaining
        return observation, reward, bool(terminated), bool(truncated) or self.t >= self.cap, info

    def render(self) -> np.ndarray:
        """The environment's own frame, for ``gaframe replay``: Gymnasium draws one only when made with
        ``render_mode="rgb_array"``, so a run to replay is made with ``--set render_mode=rgb_array``."""
        if getattr(self.env, "render_mode", None) != "rgb_array":
            raise GaframeError(f"environment 'gym': {self.id} was made with render_mode="
                               f"{getattr(self.env, 'render_mode', None)!r}; Gymnasium gives frames only with "
                               f"render_mode='rgb_array': to replay, make the run with --set render_mode=rgb_array")
        return self.env.render()

    def random_observations(self, steps: int, seed: int = 0) -> list[Any]:
        """Observations of ``steps`` steps of uniformly random actions, seeded (for bounds and quantiles)."""
        space = self.action_space
        space.seed(seed)
        episode = 0
        observation, _ = self.reset(seed=seed)
        seen = [observation]
        for _ in range(steps - 1):
            observation, _, terminated, truncated, _ = self.step(space.sample())
            seen.append(observation)
            if terminated or truncated:
                episode += 1
                observation, _ = self.reset(seed=seed + episode)
                seen.append(observation)
        return seen[:steps]

    # -- the batch path ----------------------------------------------------------------------
    def supports_batch(self, perception: Any, codec: Any) -> bool:
        from gaframe_gymnasium.spaces import GymActions, GymAuto

        self._exact_codes = None
        self._trees = None
        if self._mdp is not None and self._exact_plays(perception, codec):
            self._exact_codes = np.array([perception(s) for s in range(self._mdp.states)], dtype=np.int64)
            self._perception, self._codec = perception, codec
            return True
        if is_static(self.id) and type(codec) is GymActions and codec.kind == "discrete":
            from gaframe_gymnasium.tree import EpisodeTrees

            self._trees = EpisodeTrees(self.env, perception, self.cap, self._remaining)  # any perception
            self._perception, self._codec = perception, codec
            return True
        if self.vector == "off" or self._vector_kwargs is None:
            return False
        if self.vector == "auto" and self.family not in VECTOR_FASTER:
            return False
        if (type(perception) is GymAuto and perception.vectorizable and type(codec) is GymActions
                and codec.kind == "discrete"):
            self._perception, self._codec = perception, codec  # the run's: rollout_batch plays them
            return True
        return False

    def _exact_plays(self, perception: Any, codec: Any) -> bool:
        """The exact path plays gym-auto's index codes of the Discrete observation with gym-actions' Discrete
        actions (the table's action is the policy's action in each state)."""
        from gaframe_gymnasium.spaces import GymActions, GymAuto

        return (type(perception) is GymAuto and perception._discrete is not None and type(codec) is GymActions
                and codec.kind == "discrete")

    @property
    def suggested_settings(self) -> dict[str, Any]:
        """What a run that names no engine or mutation rate plays (the kernel asks once the batch path is
        chosen): where the exact path plays a toy-text grid, a sparse reward (every table scores the same
        until one reaches the goal), the credit engine (policy switching on each state's exact value) with
        each entry redrawn at 0.02, for up to 1000 generations; where a static MiniGrid's tree path plays,
        the kernel's GA with each entry redrawn at 0.02 (on LavaGapS5 it learns 10 of 10 seeds where bit
        flips at 0.05 learn 2); elsewhere the kernel's defaults. docs/sparse.md measures the choices against
        novelty, the paper's GA and Q-learning."""
        if self._trees is not None:
            return {"mutation": SPARSE_MUTATION, "mutation_rate": SPARSE_RATE}
        if not self.batch_exact:
            return {}
        return {"engine": SPARSE_ENGINE, "mutation": SPARSE_MUTATION, "mutation_rate": SPARSE_RATE,
                "generations": SPARSE_GENERATIONS}

    @property
    def batch_exact(self) -> bool:
        """The batch path computes each table's expected episode from the transition table (see the module)."""
        return self._exact_codes is not None

    def batch_refusal(self, perception: Any, codec: Any) -> str:
        """Why :meth:`supports_batch` says no, for ``--rollout batch``'s error: what is missing."""
        from gaframe_gymnasium.spaces import GymActions, GymAuto

        if self._mdp is not None:
            return ("the exact path plays gym-auto's codes of the Discrete observation with gym-actions' Discrete "
                    "actions only")
        if self.vector == "off":
            return "vector=off"
        if self._vector_kwargs is None:
            return (f"{self.id} has no vector form the bridge can start in the single environment's state (it "
                    f"has for: {', '.join(sorted(VECTOR_SYNC))})")
        if self.vector == "auto" and self.family not in VECTOR_FASTER:
            return (f"vector=auto plays {self.id} one environment at a time, which measured faster; --set "
                    f"vector=on plays its lockstep path")
        if not (type(perception) is GymAuto and perception.vectorizable):
            return "the lockstep path computes gym-auto's codes only (Box bins of fixed bounds, Discrete)"
        if not (type(codec) is GymActions and codec.kind == "discrete"):
            return "the lockstep path plays gym-actions on a Discrete action space only"
        return ""

    def _vector(self, count: int) -> Any:
        if self._vector_env is None or self._vector_count != count:
            import gymnasium

            if self._vector_env is not None:
                self._vector_env.close()
            self._vector_env = gymnasium.make_vec(self.id, num_envs=count, vectorization_mode="vector_entry_point",
                                                  **self._vector_kwargs)
            self._vector_count = count
        return self._vector_env

    def rollout_batch(self, tables: np.ndarray, *, seed: int | None = None, scenario: int = 0) -> Episodes:
        """Every table plays one episode with ``seed``, all in lockstep (tables: (N, 2**n, m) codes).

        It plays the perception and codec ``supports_batch`` last said yes to (the run's).
        ``scenario`` is the kernel's (a Gymnasium environment is one scenario).
        """
        from gaframe_gymnasium.spaces import GymActions, GymAuto

        perception = self._perception or GymAuto(self)
        codec = self._codec or GymActions(self)
        tables = np.asarray(tables, dtype=np.int64)
        count, entries, m = tables.shape
        if self._exact_codes is not None:
            return self._exact_episodes(tables, codec)
        if self._trees is not None:
            if m > 1:  # an action series: the tree's nodes are states where a table decides, one action each
                return self._one_by_one(tables, perception, codec, seed)
            return self._trees.play(codec.lookup[tables[:, :, 0]], entries, seed)
        if count < VECTOR_MIN_TABLES and self.vector == "auto":
            return self._one_by_one(tables, perception, codec, seed)
        actions = codec.lookup[tables]
        vector = self._vector(count)
        vector.reset(seed=seed)
        first, _ = self.env.reset(seed=seed)
        VECTOR_SYNC[self.family](vector, self.env, count)
        observations = np.repeat(np.asarray(first)[None], count, axis=0)
        rows = np.arange(count)
        alive = np.ones(count, dtype=bool)
        steps = np.zeros(count, dtype=np.int64)
        total = np.zeros(count, dtype=np.float64)
        last = np.zeros(count, dtype=np.float64)
        terminated = np.zeros(count, dtype=bool)
        truncated = np.zeros(count, dtype=bool)
        visited = np.zeros((count, entries), dtype=bool)
        entry = np.zeros(count, dtype=np.int64)
        position = 0 if m == 1 else np.zeros(count, dtype=np.int64)
        while alive.any():
            deciding = alive if m == 1 else alive & (position == 0)
            if deciding.any():
                codes = perception.codes(observations[deciding])
                entry[deciding] = codes
                visited[rows[deciding], codes] = True
            observations, reward, ended, cut, _ = vector.step(actions[rows, entry, position])
            reward = np.asarray(reward, dtype=np.float64)
            total[alive] += reward[alive]
            last[alive] = reward[alive]
            steps[alive] += 1
            ended = np.asarray(ended, dtype=bool) & alive
            cut = (np.asarray(cut, dtype=bool) | (steps >= self.cap)) & alive & ~ended
            terminated |= ended
            truncated |= cut
            alive &= ~(ended | cut)
            if m > 1:
                position = np.where(ended | cut, 0, (position + 1) % m)
        return Episodes(steps=steps, reward=total, terminated=terminated, truncated=truncated,
                        info={"last_reward": last}, visited=visited)

    def _one_by_one(self, tables: np.ndarray, perception: Any, codec: Any, seed: int | None) -> Episodes:
        """Each table's episode played by the reference path, one after another (where a batch path does not
        play these tables)."""
        from gaframe import rollout

        return Episodes.stack([rollout(self, perception, t, codec, seed=seed) for t in tables])

    def _exact_episodes(self, tables: np.ndarray, codec: Any) -> Episodes:
        """Every table's expected episode, from the transition table (see the module's docstring)."""
        mdp, codes = self._mdp, self._exact_codes
        assert mdp is not None and codes is not None
        count, entries, m = tables.shape
        if m > 1 and not mdp.deterministic:
            raise GaframeError(f"environment 'gym': the exact path plays one action per table entry; with an "
                               f"action series (series_length {m}) on {self.id}, use --set exact=off")
        if m > 1:  # one start, deterministic moves: the one episode, played
            return self._one_by_one(tables, self._perception, codec, None)
        start = int(getattr(self.action_space, "start", 0))
        policies = codec.lookup[tables[:, codes, 0]] - start  # (N, states): the action in each state
        played = mdp.play(policies)
        visited = np.zeros((count, entries), dtype=bool)
        seen = played["reached"]
        rows, states = np.nonzero(seen)
        visited[rows, codes[states]] = True
        ended = played["terminated"]
        terminated = ended >= 0.5
        episodes = Episodes(steps=np.rint(played["steps"]).astype(np.int64), reward=played["reward"],
                            terminated=terminated, truncated=~terminated,
                            info={"last_reward": played["goal"], "goal": played["goal"], "ended": ended},
                            visited=visited)
        self._played = (episodes, policies, entries, played.get("values"))
        return episodes

    def credit(self, episodes: Episodes) -> np.ndarray | None:
        """For an engine that wants credit: on the exact path, each table's expected return from every state
        on (``KnownMDP.values``), at the entry its perception code is; NaN at entries no state has. Episodes
        played otherwise (sampled, or by the reference path) get the kernel's credit (None)."""
        if self._played is None or self._played[0] is not episodes:
            return None
        _, policies, entries, values = self._played
        assert self._mdp is not None and self._exact_codes is not None
        if values is None:
            values = self._mdp.values(policies)
        credit = np.full((len(policies), entries), np.nan)
        credit[:, self._exact_codes] = values
        return credit

    def close(self) -> None:
        self.env.close()
        if self._vector_env is not None:
            self._vector_env.close()


class _FirstFrame:
    """The bridge, keeping the frame its episode starts with (for ``trajectory.png``)."""

    def __init__(self, env: GymEnv) -> None:
        self.env = env
        self.first: Any = None

    def reset(self, *, seed: int | None = None, options: Any = None) -> tuple[Any, dict[str, Any]]:
        out = self.env.reset(seed=seed, options=options)
        self.first = self.env.env.render()
        return out

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        return self.env.step(action)
