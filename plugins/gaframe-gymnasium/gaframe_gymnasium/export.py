"""gaframe's games as Gymnasium environments: ``gymnasium.make("gaframe/Maze-v0")``.

``import gaframe_gymnasium`` registers every built-in game (``gaframe/Vehicle-v0``,
``gaframe/Platformer-v0``, ``gaframe/Maze-v0``) with an entry point into this module
(``gaframe_gymnasium.register``; registering again changes nothing). ``gymnasium.make``
passes its keyword arguments on: ``observation``, ``perception``, ``codec`` and ``render_mode`` are
this module's, every other one is an option of the game (``course="pillars"``,
``map="rooms"``, ``level="gaps"``), as ``--set`` gives it in ``gaframe run``.

Spaces (docs/gymnasium-export.md):

- observation ``"raw"`` (the default): what the game's ``step`` returns, as a Gymnasium
  value. Vehicle: ``MultiBinary(5)``, the five sensor bits, leftmost first. Platformer:
  ``Discrete(4096)``, the game's own 12-bit grid code. Maze: ``MultiDiscrete([H, W, H,
  W])``, (row, column, item row, item column).
- observation ``"code"``: the perception's code, ``Discrete(2**n)``: the entry of the
  table a gaframe controller would look up (vehicle 32, platformer 4096, maze 16).
  :class:`PerceptionCode` is the same as a wrapper of a raw env.
- action: ``Discrete(2**k)``, the codec's codes (k = 2 for the three games); ``step``
  plays ``codec.decode(code)``. So that ``gaframe.load_policy(RUN)`` plays in a
  Gymnasium loop as it is, ``step`` also takes what the codec decodes to (the value
  such a policy returns: the vehicle's turn -1 is code 2). An integer in
  ``[0, 2**k)`` is always read as a code, which is right where such a decoded value
  decodes to itself (the three games' codecs); see :meth:`GameEnv.code_of`.
  :class:`ActionSeries` makes one action a whole series of m codes, as a table entry.

Reward, ``terminated``, ``truncated`` and ``info`` are the game's own, unchanged: the maze's
``info["interrupt"]`` (an item collected or missed) is where a gaframe policy starts a new
action series (``policy.reset()``), as the kernel's rollout does.
"""

from __future__ import annotations

from typing import Any, Callable

import gymnasium
import numpy as np
from gymnasium import spaces

from gaframe import GaframeError

OBSERVATIONS = ("raw", "code")


def _vehicle_space(game: Any) -> spaces.Space:
    return spaces.MultiBinary(5)


def _platformer_space(game: Any) -> spaces.Space:
    return spaces.Discrete(1 << 12)


def _maze_space(game: Any) -> spaces.Space:
    h, w = game.map.shape
    return spaces.MultiDiscrete(np.array([h, w, h, w], dtype=np.int64))


#: game name -> (raw observation space of the built game, the game's observation as a value of it)
RAW: dict[str, tuple[Callable[[Any], spaces.Space], Callable[[Any], Any]]] = {
    "vehicle": (_vehicle_space, lambda obs: np.asarray(obs, dtype=np.int8)),
    "platformer": (_platformer_space, lambda obs: np.int64(obs)),
    "maze": (_maze_space, lambda obs: np.asarray(obs, dtype=np.int64)),
}


def _registry() -> Any:
    from gaframe import get_registry

    return get_registry()


def _component(registry: Any, kind: str, name: str, options: dict[str, Any], game: Any) -> Any:
    """A perception or codec as a run builds it: a factory with a parameter ``env`` gets the game."""
    import inspect

    params = inspect.signature(registry.spec(kind, name).load()).parameters
    return registry.create(kind, name, options, **({"env": game} if "env" in params else {}))


class GameEnv(gymnasium.Env):
    """Any gaframe game, by its gaframe name, as a Gymnasium environment.

    ``GameEnv("maze", map="rooms")`` is ``gymnasium.make("gaframe/Maze-v0", map="rooms")``
    without the registry's wrappers. ``perception`` and ``codec`` name other gaframe
    components (defaults: the game's), with ``perception_options`` and ``codec_options``.
    A game this module does not know has only the ``"code"`` observation, unless its env
    has an ``observation_space`` attribute (a Gymnasium space its observations belong to).
    The built game, perception and codec are ``game``, ``perception`` and ``codec``.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 30}

    def __init__(self, game: str, *, observation: str = "raw", perception: str | None = None,
                 codec: str | None = None, perception_options: dict[str, Any] | None = None,
                 codec_options: dict[str, Any] | None = None, render_mode: str | None = None,
                 **options: Any) -> None:
        if observation not in OBSERVATIONS:
            raise GaframeError(f"observation must be one of {', '.join(map(repr, OBSERVATIONS))}, got {observation!r}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise GaframeError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        registry = _registry()
        item = registry.get("environment", game)
        spec = item.spec
        self.game_name, self.observation, self.render_mode = spec.name, observation, render_mode
        scenario = options.get(spec.scenario_option) if spec.scenario_option else None
        if isinstance(scenario, (list, tuple)) or (isinstance(scenario, str) and "," in scenario):
            raise GaframeError(f"{spec.name}: {spec.scenario_option}={scenario!r} names several; a Gymnasium env "
                               f"plays one {spec.scenario_option}: make one env for each")
        self.game = registry.create("environment", game, {**dict(spec.options), **options})
        self.perception = _component(registry, "perception", perception or spec.perception,
                                     dict(perception_options or {}), self.game)
        self.codec = _component(registry, "codec", codec or spec.codec, dict(codec_options or {}), self.game)
        self.n, self.k = int(self.perception.n), int(self.codec.k)
        self.actions = [self.codec.decode(c) for c in range(1 << self.k)]
        self._inverse = _game_actions(self.actions)
        self.action_space = spaces.Discrete(1 << self.k)
        if observation == "code":
            self.observation_space = spaces.Discrete(1 << self.n)
            self._convert: Callable[[Any], Any] = lambda obs: np.int64(self.code(obs))
        elif spec.name in RAW and item.provider.distribution == f"gaframe-{spec.name}":
            space, convert = RAW[spec.name]
            self.observation_space, self._convert = space(self.game), convert
        elif isinstance(getattr(self.game, "observation_space", None), spaces.Space):
            self.observation_space, self._convert = self.game.observation_space, lambda obs: obs
        else:
            raise GaframeError(f"gaframe_gymnasium does not know the raw observations of game {spec.name!r}; "
                               f"pass observation='code' (its perception's code, Discrete(2**{self.n}))")
        self.label = getattr(self.game, "label", spec.name)

    # -- Gymnasium's API ---------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        obs, info = self.game.reset(seed=seed, options=options)
        return self._convert(obs), dict(info)

    def step(self, action: Any):
        obs, reward, terminated, truncated, info = self.game.step(self.actions[self.code_of(action)])
        return self._convert(obs), float(reward), bool(terminated), bool(truncated), dict(info)

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gymnasium.logger.warn("render() without a render_mode: make the env with render_mode='rgb_array'")
            return None
        draw = getattr(self.game, "render", None)
        if draw is None:
            raise GaframeError(f"game {self.game_name!r} has no render()")
        return draw()

    # -- codes -------------------------------------------------------------------------------
    def code(self, observation: Any) -> int:
        """The perception's code of one of the game's observations (raw, as the game gives it)."""
        code = self.perception(observation)
        if isinstance(code, bool) or not isinstance(code, (int, np.integer)) or not 0 <= code < 1 << self.n:
            raise GaframeError(f"perception of {self.game_name!r} gave {code!r}, not a code in [0, {1 << self.n})")
        return int(code)

    def code_of(self, action: Any) -> int:
        """The action code of ``action``: a code of the action space, or a value the codec decodes to."""
        if isinstance(action, np.ndarray) and action.shape == ():
            action = action.item()
        if isinstance(action, (int, np.integer)) and not isinstance(action, bool) and 0 <= action < 1 << self.k:
            return int(action)
        try:
            return self._inverse[action]
        except (KeyError, TypeError):
            raise GaframeError(f"{self.game_name}: action {action!r} is neither a code of {self.action_space} nor "
                               f"one of the game's actions {self.actions}") from None


def _game_actions(actions: list[Any]) -> dict[Any, int]:
    """Decoded action -> its code, for the decoded values that cannot be taken for another code.

    A decoded value that is itself an integer code is read as that code; that is right only
    where that code decodes to the same value (the vehicle's 0 and 1, the maze's moves).
    """
    inverse: dict[Any, int] = {}
    for code, value in enumerate(actions):
        try:
            hash(value)
        except TypeError:
            continue
        inverse.setdefault(value, code)
    return inverse


class VehicleEnv(GameEnv):
    """``gaframe/Vehicle-v0``: the vehicle; options as ``gaframe run --env vehicle`` (course, laps, ...)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 30}

    def __init__(self, **options: Any) -> None:
        super().__init__("vehicle", **options)


class PlatformerEnv(GameEnv):
    """``gaframe/Platformer-v0``: the side-scroller; options level, difficulty, level_seed, max_ticks."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 60}

    def __init__(self, **options: Any) -> None:
        super().__init__("platformer", **options)


class MazeEnv(GameEnv):
    """``gaframe/Maze-v0``: the map navigator; options map, map_seed, items, steps_per_item."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(self, **options: Any) -> None:
        super().__init__("maze", **options)


class PerceptionCode(gymnasium.ObservationWrapper, gymnasium.utils.RecordConstructorArgs):
    """A raw gaframe env (``observation="raw"``) seen through its perception: ``Discrete(2**n)`` codes.

    It records its (no) arguments, as Gymnasium's own wrappers do, so ``env.spec`` describes the
    wrapped env, ``env.spec.make()`` rebuilds it and ``check_env`` accepts it."""

    def __init__(self, env: gymnasium.Env) -> None:
        gymnasium.utils.RecordConstructorArgs.__init__(self)
        gymnasium.ObservationWrapper.__init__(self, env)
        base = env.unwrapped
        if not isinstance(base, GameEnv) or base.observation != "raw":
            raise GaframeError("PerceptionCode wraps a gaframe env made with observation='raw'")
        self.observation_space = spaces.Discrete(1 << base.n)

    def observation(self, observation: Any) -> np.int64:
        game = self.env.unwrapped
        return np.int64(game.code(_as_game(game.game_name, observation)))


class ActionSeries(gymnasium.Wrapper, gymnasium.utils.RecordConstructorArgs):
    """One action of an agent is a whole action series of ``m`` codes, as a gaframe table's entry.

    The action space is ``Discrete(2**(k*m))``: action ``a`` plays the codes of ``a``
    written in base ``2**k``, the most significant first (the maze with m=4: 256 series of
    4 moves). The series stops early where the episode ends or the game's info says
    ``interrupt``, as in gaframe's rollout; the reward is the sum over the moves played,
    ``info["moves"]`` their number. It records ``m``, so ``env.spec.make()`` rebuilds it.
    """

    def __init__(self, env: gymnasium.Env, m: int) -> None:
        gymnasium.utils.RecordConstructorArgs.__init__(self, m=m)
        gymnasium.Wrapper.__init__(self, env)
        if isinstance(m, bool) or not isinstance(m, int) or m < 1:
            raise GaframeError(f"ActionSeries: m must be an integer >= 1, got {m!r}")
        base = env.action_space
        if not isinstance(base, spaces.Discrete):
            raise GaframeError(f"ActionSeries needs a Discrete action space, got {base}")
        self.m, self.base = m, int(base.n)
        self.action_space = spaces.Discrete(self.base ** m)

    def series(self, action: Any) -> list[int]:
        """The codes of ``action``, first to last."""
        a = int(action)
        codes = []
        for _ in range(self.m):
            a, code = divmod(a, self.base)
            codes.append(code)
        return codes[::-1]

    def step(self, action: Any):
        total, moves = 0.0, 0
        for code in self.series(action):
            observation, reward, terminated, truncated, info = self.env.step(code)
            total += float(reward)
            moves += 1
            if terminated or truncated or info.get("interrupt"):
                break
        return observation, total, terminated, truncated, dict(info, moves=moves)


def _as_game(game: str, observation: Any) -> Any:
    """A raw Gymnasium observation as the game's step returns it (a tuple where the game gives one)."""
    if game in ("vehicle", "maze"):
        return tuple(int(v) for v in observation)
    if game == "platformer":
        return int(observation)
    return observation
