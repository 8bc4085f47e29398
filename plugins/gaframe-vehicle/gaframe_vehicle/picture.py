"""The elitist's trajectory over the course, like the paper's Figure 5."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def draw_trajectories(episodes, path: Path, envs) -> None:
    """One panel per episode, two to a row; ``envs[i]`` is the env (the course) that played ``episodes[i]``."""
    count = len(episodes)
    if len(envs) != count:
        raise ValueError(f"draw: {count} episodes but {len(envs)} environments; give one env per episode")
    cols = min(count, 2)
    rows = (count + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(7 * cols, 5 * rows), squeeze=False)
    for ax in axes.flat[count:]:
        ax.axis("off")
    for ax, episode, env in zip(axes.flat, episodes, envs):
        course = env.course
        for w in course.walls:
            ax.plot([w[0], w[2]], [w[1], w[3]], color="black", lw=1.5)
        for g in course.gates:
            ax.plot([g[0], g[2]], [g[1], g[3]], color="tab:green", lw=0.6, alpha=0.35)
        xs = np.array([t["x"] for t in episode.trace])
        ys = np.array([t["y"] for t in episode.trace])
        ax.plot(xs, ys, color="tab:blue", lw=1.2, label="elitist")
        ax.plot(xs[:1], ys[:1], "o", color="tab:green", label="start")
        last = episode.info
        if last.get("crashed"):
            ax.plot(xs[-1:], ys[-1:], "X", color="red", ms=12, label="crash")
            status = f"crashed after {episode.steps} steps"
        elif last.get("finished"):
            status = f"{env.laps} laps in {episode.steps} steps"
        else:
            status = f"step cap after {episode.steps} steps"
        ax.set_title(f"{course.name}: {status}, gates {last['progress']}/{last['required']}")
        ax.set_aspect("equal")
        ax.legend(loc="upper right", fontsize=8)
        ax.set_xticks([])
        ax.set_yticks([])
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
