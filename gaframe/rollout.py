"""One episode: environment + perception + table + codec -> Episode.

The step loop here is plain Python over plain objects: no pluggy, no registry.
Codes are decoded to actions once per episode, not once per step.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np

from gaframe.protocols import ActionCodec, Environment, Perception


@dataclass
class Episode:
    """What happened when one table played one episode.

    ``visited[s]`` is True where the table's entry s was used; ``info`` is the
    environment's last info dict; ``trace`` holds every step's info when the
    episode was recorded (for plots and ``elitist.json``), else it is empty.
    """

    steps: int
    reward: float
    terminated: bool
    truncated: bool
    info: dict[str, Any]
    visited: np.ndarray
    decisions: int = 0
    trace: list[dict[str, Any]] = field(default_factory=list)


@dataclass
class Episodes:
    """A batch of finished episodes as columns, which is what a Fitness reads.

    ``info`` maps each key of the environments' final info dicts to an array
    with one value per episode.
    """

    steps: np.ndarray
    reward: np.ndarray
    terminated: np.ndarray
    truncated: np.ndarray
    info: dict[str, np.ndarray]
    visited: np.ndarray

    def __len__(self) -> int:
        return len(self.steps)

    @classmethod
    def stack(cls, episodes: Sequence[Episode]) -> Episodes:
        keys = episodes[0].info.keys() if episodes else ()
        return cls(
            steps=np.array([e.steps for e in episodes], dtype=np.int64),
            reward=np.array([e.reward for e in episodes], dtype=np.float64),
            terminated=np.array([e.terminated for e in episodes], dtype=bool),
            truncated=np.array([e.truncated for e in episodes], dtype=bool),
            info={k: np.array([e.info.get(k) for e in episodes]) for k in keys},
            visited=np.array([e.visited for e in episodes], dtype=bool),
        )


def rollout(
    env: Environment,
    perception: Perception,
    table: np.ndarray,
    codec: ActionCodec,
    *,
    seed: int | None = None,
    options: Mapping[str, Any] | None = None,
    record: bool = False,
    max_steps: int = 1_000_000,
) -> Episode:
    """Play one episode with ``table`` (shape (2**n, m) of action codes).

    At each decision the perception's code s selects entry s; its m actions
    are played in order, stopping early when the episode ends or when the
    environment's info says ``interrupt`` (a sub-goal reached, e.g. an item
    collected), then the environment is perceived again. ``max_steps`` is a safety net; games
    bring their own step cap and report it as ``truncated``.
    """
    actions = [codec.decode(c) for c in range(1 << codec.k)]
    series = [[actions[c] for c in row] for row in np.asarray(table).tolist()]
    visited = np.zeros(len(series), dtype=bool)
    obs, info = env.reset(seed=seed, options=options)
    trace = [dict(info)] if record else []
    steps = decisions = 0
    total = 0.0
    terminated = truncated = False
    while not (terminated or truncated) and steps < max_steps:
        s = perception(obs)
        visited[s] = True
        decisions += 1
        for action in series[s]:
            obs, reward, terminated, truncated, info = env.step(action)
            total += reward
            steps += 1
            if record:
                trace.append(dict(info, code=s))
            if terminated or truncated or info.get("interrupt"):
                break
    return Episode(steps, total, bool(terminated), bool(truncated or not terminated),
                   dict(info), visited, decisions, trace)
