"""The elitist's path over the map, items numbered in order, like the paper's Figure 12.

Drawn with Pillow, which imports in milliseconds (matplotlib took about a second of every
``gaframe run``). Each panel's title is also stored in the PNG's ``panels`` text chunk (a
JSON list), so a program can read what was drawn.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

PANEL = (810, 450)  # pixels: the 9 x 5 inch panel at 90 dpi the matplotlib picture had
TITLE = 24
MARGIN = 12
ROAD, WALL, START = (255, 255, 255), (150, 150, 150), (44, 160, 44)


def font(size: int):
    from PIL import ImageFont

    try:
        return ImageFont.load_default(size=size)
    except (TypeError, OSError):  # Pillow without FreeType: its fixed bitmap font
        return ImageFont.load_default()


def viridis(count: int) -> list[tuple[int, int, int]]:
    """``count`` colours from dark blue to yellow-green, as matplotlib's viridis over [0, 0.9]."""
    stops = np.array([[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [189, 223, 38]], dtype=float)
    at = np.linspace(0, 0.9, max(count, 1)) / 0.9 * (len(stops) - 1)
    low = np.minimum(at.astype(int), len(stops) - 2)
    mix = (at - low)[:, None]
    return [tuple(int(v) for v in row) for row in (stops[low] * (1 - mix) + stops[low + 1] * mix).round()][:count]


def draw_paths(episodes, path: Path, envs) -> None:
    """One panel per episode, one under another; ``envs[i]`` is the env (the map) that played ``episodes[i]``."""
    from PIL import Image, ImageDraw, PngImagePlugin

    count = len(episodes)
    if len(envs) != count:
        raise ValueError(f"draw: {count} episodes but {len(envs)} environments; give one env per episode")
    width, height = PANEL
    image = Image.new("RGB", (width, height * count), "white")
    pen = ImageDraw.Draw(image)
    title_font, number_font = font(14), font(11)
    titles = []
    for i, (episode, env) in enumerate(zip(episodes, envs)):
        oy = i * height
        mp = env.map
        h, w = mp.shape
        size = min((width - 2 * MARGIN) / w, (height - TITLE - 2 * MARGIN) / h)  # pixels per cell
        x0 = (width - size * w) / 2
        y0 = oy + TITLE + (height - TITLE - size * h) / 2

        def centre(r, c):
            return x0 + (c + 0.5) * size, y0 + (r + 0.5) * size

        grid = np.where(np.asarray(mp.road)[:, :, None], ROAD, WALL).astype(np.uint8)
        tiles = Image.fromarray(grid, "RGB").resize((max(1, round(size * w)), max(1, round(size * h))),
                                                    Image.NEAREST)
        image.paste(tiles, (round(x0), round(y0)))
        rows = np.array([t["row"] for t in episode.trace], dtype=float)
        cols = np.array([t["col"] for t in episode.trace], dtype=float)
        items = np.array([t["item"] for t in episode.trace])
        colours = viridis(len(mp.items))
        for k in range(len(mp.items)):  # one colour per item's leg of the path
            sel = np.flatnonzero(items == k)
            if sel.size:
                sel = np.concatenate([sel, sel[-1:] + 1]) if sel[-1] + 1 < len(rows) else sel
                jitter = 0.08 * (k - len(mp.items) / 2)
                points = [centre(r + jitter, c + jitter) for r, c in zip(rows[sel], cols[sel])]
                if len(points) > 1:
                    pen.line(points, fill=colours[k], width=max(2, round(size / 6)), joint="curve")
        sx, sy = centre(*mp.start)
        half = size * 0.35
        pen.rectangle([sx - half, sy - half, sx + half, sy + half], fill=START)
        for k, (r, c) in enumerate(mp.items):
            cx, cy = centre(r, c)
            radius = size * 0.42
            pen.ellipse([cx - radius, cy - radius, cx + radius, cy + radius], fill=colours[k], outline="black")
            label = str(k + 1)
            pen.text((cx - pen.textlength(label, font=number_font) / 2, cy - 6), label, fill="white",
                     font=number_font)
        last = episode.info
        title = f"{mp.name}: {last['collected']}/{last['items']} items in {episode.steps} moves"
        titles.append(title)
        pen.text(((width - pen.textlength(title, font=title_font)) / 2, oy + 5), title, fill="black",
                 font=title_font)
    info = PngImagePlugin.PngInfo()
    info.add_text("panels", json.dumps(titles))
    image.save(path, pnginfo=info, compress_level=1)  # fast; the picture is a few flat colours
