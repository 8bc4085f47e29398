"""Fitness for any Gymnasium environment: its return, normalized, or its success rate.

Both are per episode; the kernel averages them over ``--episodes N`` (each episode with
its own seed) and over the held-out seeds of the validation.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from gaframe import Episodes, GaframeError

from gaframe_gymnasium.known import RETURNS


class NormalizedReturn:
    """(return - low) / (high - low), clipped to [0, 1].

    ``high`` defaults to the spec's ``reward_threshold`` (the return Gymnasium calls
    solved), ``low`` to the worst return of a known environment (``known.RETURNS``; -the
    step cap for those that give -1 a step) or 0;
    either can be given (``--set fitness.low=-200 --set fitness.high=-110``).
    """

    def __init__(self, env: Any, low: float | None = None, high: float | None = None) -> None:
        known_low, known_high = RETURNS.get(getattr(env, "family", ""), (None, None))
        spec = getattr(env, "spec", None)
        threshold = getattr(spec, "reward_threshold", None)
        name = getattr(env, "id", "this environment")
        high = high if high is not None else known_high if known_high is not None else threshold
        if high is None:
            raise GaframeError(f"fitness 'normalized-return': {name} has no reward_threshold in its spec; give the "
                               f"return that counts as solved: --set fitness.high=VALUE (and fitness.low=VALUE)")
        if known_low in ("-cap", "-10cap"):
            known_low = -float(getattr(env, "cap")) * (10 if known_low == "-10cap" else 1)
        low = low if low is not None else known_low if known_low is not None else 0.0
        for what, value in (("low", low), ("high", high)):
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value):
                raise GaframeError(f"fitness 'normalized-return': {what} must be a finite number, got {value!r}")
        if not low < high:
            raise GaframeError(f"fitness 'normalized-return': low ({low}) must be below high ({high}) for {name}; "
                               f"set fitness.low and fitness.high")
        self.low, self.high = float(low), float(high)

    def __call__(self, episodes: Episodes) -> np.ndarray:
        return np.clip((np.asarray(episodes.reward, dtype=np.float64) - self.low) / (self.high - self.low), 0.0, 1.0)


class Success:
    """1 for an episode that terminated (not truncated) with a positive last reward, else 0.

    ``last_reward="any"`` counts every terminated episode: for environments whose goal
    gives no positive reward (MountainCar, CliffWalking: -1 a step up to the goal) but
    end only there. On the exact path (``Episodes.info`` holds the probabilities ``goal`` and
    ``ended``) it is the probability itself: the expected success.
    """

    def __init__(self, last_reward: str = "positive") -> None:
        if last_reward not in ("positive", "any"):
            raise GaframeError(f"fitness 'success': last_reward must be 'positive' or 'any', got {last_reward!r}")
        self.any = last_reward == "any"

    def __call__(self, episodes: Episodes) -> np.ndarray:
        exact = episodes.info.get("ended" if self.any else "goal")
        if exact is not None and "goal" in episodes.info and "ended" in episodes.info:
            return np.clip(np.asarray(exact, dtype=np.float64), 0.0, 1.0)
        done = np.asarray(episodes.terminated, dtype=bool) & ~np.asarray(episodes.truncated, dtype=bool)
        if not self.any:
            done &= np.asarray(episodes.info["last_reward"], dtype=np.float64) > 0
        return done.astype(np.float64)


class MinigridProgress:
    """MiniGrid, shaped: 1 for an episode that reached the goal; else ``weight * (1 - left / at start)``,
    where ``left`` is the fewest moves still needed to the goal where the episode ended (picking up the
    key and opening the door included, turning aside: ``minigrid.remaining``), and 0 for an episode that
    ended in lava or anywhere the goal cannot be reached from. A sparse task (LavaGap, DoorKey: no
    reward before the goal) then rewards getting closer; ``success`` is the paper's fitness to report
    beside it."""

    def __init__(self, env: Any, weight: float = 0.5) -> None:
        from gaframe_gymnasium.tree import is_minigrid

        if not is_minigrid(str(getattr(env, "id", ""))):
            raise GaframeError(f"fitness 'minigrid-progress' measures the way left to a MiniGrid goal; "
                               f"{getattr(env, 'id', 'this game')} is not a MiniGrid environment")
        if isinstance(weight, bool) or not isinstance(weight, (int, float)) or not 0 < weight < 1:
            raise GaframeError(f"fitness 'minigrid-progress': weight must be a number between 0 and 1 (the most "
                               f"an episode short of the goal scores), got {weight!r}")
        self.weight = float(weight)

    def __call__(self, episodes: Episodes) -> np.ndarray:
        terminated = np.asarray(episodes.terminated, dtype=bool) & ~np.asarray(episodes.truncated, dtype=bool)
        goal = terminated & (np.asarray(episodes.info["last_reward"], dtype=np.float64) > 0)
        left = np.asarray(episodes.info["remaining"], dtype=np.float64)
        start = np.asarray(episodes.info["start_remaining"], dtype=np.float64)
        with np.errstate(invalid="ignore", divide="ignore"):
            progress = np.where(np.isfinite(left) & np.isfinite(start) & (start > 0), 1.0 - left / start, 0.0)
        progress = np.clip(np.nan_to_num(progress, nan=0.0), 0.0, 1.0)
        return np.where(goal, 1.0, np.where(terminated, 0.0, self.weight * progress))
