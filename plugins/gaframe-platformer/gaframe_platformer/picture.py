"""The elitist's run over the whole level, like the paper's Figure 8.

Drawn with Pillow, which imports in milliseconds (matplotlib took about a second of every
``gaframe run``). Each panel's title is also stored in the PNG's ``panels`` text chunk (a
JSON list), so a program can read what was drawn.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from gaframe_platformer import physics as P

PANEL = (1440, 256)  # pixels: the 18 x 3.2 inch panel at 80 dpi the matplotlib picture had
TITLE = 20
MARGIN = 8
SOLID, HOLE, FLAG, ENEMY, PATH, DEATH = (89, 89, 89), (0, 0, 0), (44, 160, 44), (214, 39, 40), (31, 119, 180), \
    (255, 0, 0)


def font(size: int):
    from PIL import ImageFont

    try:
        return ImageFont.load_default(size=size)
    except (TypeError, OSError):  # Pillow without FreeType: its fixed bitmap font
        return ImageFont.load_default()


def draw_runs(episodes, path: Path, envs) -> None:
    """One panel per episode, one under another; ``envs[i]`` is the env (the level) that played ``episodes[i]``."""
    from PIL import Image, ImageDraw, PngImagePlugin

    count = len(episodes)
    if len(envs) != count:
        raise ValueError(f"draw: {count} episodes but {len(envs)} environments; give one env per episode")
    width, height = PANEL
    image = Image.new("RGB", (width, height * count), "white")
    pen = ImageDraw.Draw(image)
    text = font(13)
    titles = []
    for i, (episode, env) in enumerate(zip(episodes, envs)):
        oy = i * height
        lv = env.level
        rows, cols = lv.shape
        scale = min((width - 2 * MARGIN) / (cols * P.TILE), (height - TITLE - 2 * MARGIN) / (rows * P.TILE))
        x0 = (width - scale * cols * P.TILE) / 2
        y0 = oy + TITLE + MARGIN

        def px(x, y):  # level pixels (y down) -> picture pixels
            return x0 + scale * x, y0 + scale * y

        grid = np.where(np.asarray(lv.solid)[:, :, None], SOLID, (255, 255, 255)).astype(np.uint8)
        tiles = Image.fromarray(grid, "RGB").resize((max(1, round(scale * cols * P.TILE)),
                                                     max(1, round(scale * rows * P.TILE))), Image.NEAREST)
        image.paste(tiles, (round(x0), round(y0)))
        for hole in np.flatnonzero(lv.holes[-1]):  # a small triangle under each hole
            hx, hy = px((hole + 0.5) * P.TILE, rows * P.TILE - 4)
            pen.polygon([(hx - 3, hy - 3), (hx + 3, hy - 3), (hx, hy + 2)], fill=HOLE)
        fx, _ = px(lv.flag * P.TILE, 0)
        pen.line([(fx, y0), (fx, y0 + scale * rows * P.TILE)], fill=FLAG, width=3)
        xs_all = np.array([t["x"] for t in episode.trace])
        for e in range(len(lv.enemies)):  # replay when each enemy woke up, then its shared path
            woke = np.flatnonzero(xs_all + P.VIEW >= env.enemy_x0[e])
            if not woke.size:
                continue
            age = np.arange(woke[0], len(xs_all)) - woke[0]
            alive = env.ealive[age, e]
            ex, ey = env.ex[age, e][alive], env.ey[age, e][alive]
            points = [px(x + P.EW / 2, y + P.EH / 2) for x, y in zip(ex, ey)]
            if len(points) > 1:
                pen.line(points, fill=ENEMY, width=1)
            sx, sy = px(env.ex[0, e] + P.EW / 2, env.ey[0, e] + P.EH / 2)
            pen.rectangle([sx - 2, sy - 2, sx + 2, sy + 2], fill=ENEMY)
        points = [px(t["x"] + P.CW / 2, t["y"] + P.CH / 2) for t in episode.trace]
        if len(points) > 1:
            pen.line(points, fill=PATH, width=2)
        ticks = episode.steps
        last = episode.info
        if last["died"]:
            x, y = points[-1]
            pen.line([(x - 6, y - 6), (x + 6, y + 6)], fill=DEATH, width=3)
            pen.line([(x - 6, y + 6), (x + 6, y - 6)], fill=DEATH, width=3)
            status = f"died in a {last['died']} after {ticks} ticks" if last["died"] == "hole" else \
                f"caught by an enemy after {ticks} ticks"
        elif last["flag"]:
            status = f"reached the flag in {ticks} ticks"
        else:
            status = f"step cap after {ticks} ticks"
        title = f"{lv.name}: {status}, progress {last['progress']:.2f}"
        titles.append(title)
        pen.text(((width - pen.textlength(title, font=text)) / 2, oy + 3), title, fill="black", font=text)
    info = PngImagePlugin.PngInfo()
    info.add_text("panels", json.dumps(titles))
    image.save(path, pnginfo=info, compress_level=1)  # fast; the picture is a few flat colours
