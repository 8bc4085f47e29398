"""``archive.png``: a MAP-Elites run's archive, the behaviour space coloured by fitness.

Drawn when a map-elites run ends (the plugin's ``gaframe_run_finished``), from the archive its last
checkpoint holds: the first two behaviour dimensions as a grid of ``bins`` x ``bins`` cells, each
coloured by the best fitness of the elites in it over the other dimensions; empty cells are blank.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

def archive_grid(cells: np.ndarray, fitness: np.ndarray, bins: int, dims: int) -> np.ndarray:
    """(bins, bins) best fitness per cell of the first two dimensions (NaN where no elite); one dimension
    is drawn as a single row."""
    grid = np.full((bins, bins if dims >= 2 else 1), np.nan)
    if not len(cells):
        return grid
    index = np.array(np.unravel_index(cells, (bins,) * dims))
    rows, cols = index[0], (index[1] if dims >= 2 else np.zeros_like(index[0]))
    for r, c, f in zip(rows, cols, fitness):
        if not grid[r, c] >= f:
            grid[r, c] = f
    return grid


def draw_archive(checkpoint: Path, path: Path) -> bool:
    """Draw the archive in ``checkpoint`` (a run's ``checkpoint.npz``) to ``path``; False if it holds none."""
    with np.load(checkpoint, allow_pickle=False) as data:
        if not all(f"engine.{k}" in data for k in ("cells", "elite_fitness")):
            return False
        cells, fitness = data["engine.cells"], data["engine.elite_fitness"]
    import json

    meta = json.loads(str(np.load(checkpoint, allow_pickle=False)["meta"]))
    engine = meta.get("engine", {})
    bins, dims = int(engine.get("bins", 10)), int(engine.get("dims", 0))
    names = tuple(engine.get("names", ()))
    if not dims:
        return False
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    grid = archive_grid(cells, fitness, bins, dims)
    fig, ax = plt.subplots(figsize=(5.5, 4.5))
    shown = ax.imshow(grid, origin="lower", cmap="viridis", vmin=0.0, vmax=1.0, aspect="auto",
                      extent=(0, 1, 0, 1) if dims >= 2 else (0, 1, 0, 1))
    fig.colorbar(shown, ax=ax, label="best fitness in the cell")
    label = lambda i, fallback: names[i] if len(names) > i else fallback  # noqa: E731
    ax.set_ylabel(label(0, "behaviour 1"))
    ax.set_xlabel(label(1, "behaviour 2") if dims >= 2 else "")
    ax.set_title(f"MAP-Elites archive: {len(cells)} of {bins ** dims} cells filled")
    fig.tight_layout()
    fig.savefig(path, dpi=90, format="png")
    plt.close(fig)
    return True
