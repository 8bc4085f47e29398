"""The elitist's run over the whole level, like the paper's Figure 8."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from gaframe_platformer import physics as P  # noqa: E402


def draw_runs(episodes, path: Path, envs) -> None:
    """One panel per episode, one under another; ``envs[i]`` is the env (the level) that played ``episodes[i]``."""
    count = len(episodes)
    if len(envs) != count:
        raise ValueError(f"draw: {count} episodes but {len(envs)} environments; give one env per episode")
    fig, axes = plt.subplots(count, 1, figsize=(18, 3.2 * count), squeeze=False)
    for ax, episode, env in zip(axes[:, 0], episodes, envs):
        lv = env.level
        rows, cols = lv.shape
        ax.imshow(np.where(lv.solid, 0.35, 1.0), cmap="gray", vmin=0, vmax=1, origin="upper",
                  extent=(0, cols * P.TILE, rows * P.TILE, 0), interpolation="nearest")
        holes = np.flatnonzero(lv.holes[-1])
        ax.scatter((holes + 0.5) * P.TILE, np.full(len(holes), rows * P.TILE - 4), marker="v", color="black",
                   s=12, label="hole")
        ax.axvline(lv.flag * P.TILE, color="tab:green", lw=3, label="flag pole")
        ticks = episode.steps
        xs_all = np.array([t["x"] for t in episode.trace])
        for e in range(len(lv.enemies)):  # replay when each enemy woke up, then its shared path
            woke = np.flatnonzero(xs_all + P.VIEW >= env.enemy_x0[e])
            if not woke.size:
                continue
            age = np.arange(woke[0], len(xs_all)) - woke[0]
            alive = env.ealive[age, e]
            ex, ey = env.ex[age, e][alive], env.ey[age, e][alive]
            ax.plot(ex + P.EW / 2, ey + P.EH / 2, color="tab:red", lw=1, alpha=0.6,
                    label="enemy path" if e == 0 else None)
            ax.plot(env.ex[0, e] + P.EW / 2, env.ey[0, e] + P.EH / 2, "s", color="tab:red", ms=5)
        xs = np.array([t["x"] for t in episode.trace]) + P.CW / 2
        ys = np.array([t["y"] for t in episode.trace]) + P.CH / 2
        ax.plot(xs, ys, color="tab:blue", lw=1.5, label="character")
        last = episode.info
        if last["died"]:
            ax.plot(xs[-1], ys[-1], "X", color="red", ms=14, label=f"died ({last['died']})")
            status = f"died in a {last['died']} after {ticks} ticks" if last["died"] == "hole" else \
                f"caught by an enemy after {ticks} ticks"
        elif last["flag"]:
            status = f"reached the flag in {ticks} ticks"
        else:
            status = f"step cap after {ticks} ticks"
        ax.set_title(f"{lv.name}: {status}, progress {last['progress']:.2f}")
        ax.set_xlim(0, cols * P.TILE)
        ax.set_ylim(rows * P.TILE, 0)
        ax.set_aspect("equal")
        ax.set_yticks([])
        ax.legend(loc="upper left", fontsize=7, ncol=5)
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)
