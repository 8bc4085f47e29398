"""What a fitness reads: one finished episode (:class:`Episode`) and a batch of them as columns (:class:`Episodes`)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np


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
