"""The elitist's path over the map, items numbered in order, like the paper's Figure 12."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def draw_paths(episodes, path: Path, envs) -> None:
    """One panel per episode, one under another; ``envs[i]`` is the env (the map) that played ``episodes[i]``."""
    count = len(episodes)
    if len(envs) != count:
        raise ValueError(f"draw: {count} episodes but {len(envs)} environments; give one env per episode")
    fig, axes = plt.subplots(count, 1, figsize=(9, 5 * count), squeeze=False)
    for ax, episode, env in zip(axes[:, 0], episodes, envs):
        mp = env.map
        h, w = mp.shape
        ax.imshow(~mp.road, cmap="Greys", vmin=0, vmax=1.6, origin="upper",
                  extent=(-0.5, w - 0.5, h - 0.5, -0.5))
        rows = np.array([t["row"] for t in episode.trace], dtype=float)
        cols = np.array([t["col"] for t in episode.trace], dtype=float)
        items = np.array([t["item"] for t in episode.trace])
        colours = plt.cm.viridis(np.linspace(0, 0.9, len(mp.items)))
        for k in range(len(mp.items)):  # one colour per item's episode
            sel = np.flatnonzero(items == k)
            if sel.size:
                sel = np.concatenate([sel, sel[-1:] + 1]) if sel[-1] + 1 < len(rows) else sel
                jitter = 0.08 * (k - len(mp.items) / 2)
                ax.plot(cols[sel] + jitter, rows[sel] + jitter, "-", color=colours[k], lw=2, alpha=0.85)
        ax.plot(mp.start[1], mp.start[0], "s", color="tab:green", ms=12, label="start")
        for k, (r, c) in enumerate(mp.items):
            ax.plot(c, r, "o", color=colours[k], ms=16, mec="black")
            ax.text(c, r, str(k + 1), ha="center", va="center", color="white", fontsize=10, weight="bold")
        last = episode.info
        ax.set_title(f"{mp.name}: {last['collected']}/{last['items']} items in {episode.steps} moves")
        ax.set_xticks([])
        ax.set_yticks([])
        ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)

