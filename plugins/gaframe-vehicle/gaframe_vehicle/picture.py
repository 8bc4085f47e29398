"""The elitist's trajectory over the course, like the paper's Figure 5.

Drawn with Pillow, which imports in milliseconds (matplotlib took about a second of every
``gaframe run``). Each panel's title is also stored in the PNG's ``panels`` text chunk
(a JSON list), so a program can read what was drawn.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

PANEL = (630, 450)   # pixels: the 7 x 5 inch panel at 90 dpi the matplotlib picture had
TITLE = 22           # pixels above each panel's course for its title
MARGIN = 14
WALL, GATE, PATH, START, CRASH = (0, 0, 0), (196, 228, 196), (31, 119, 180), (44, 160, 44), (214, 39, 40)


def font(size: int):
    from PIL import ImageFont

    try:
        return ImageFont.load_default(size=size)
    except (TypeError, OSError):  # Pillow without FreeType: its fixed bitmap font
        return ImageFont.load_default()


def save(image, path: Path, titles: list[str]) -> None:
    from PIL import PngImagePlugin

    info = PngImagePlugin.PngInfo()
    info.add_text("panels", json.dumps(titles))
    image.save(path, pnginfo=info, compress_level=1)  # fast; the picture is a few flat colours


def draw_trajectories(episodes, path: Path, envs) -> None:
    """One panel per episode, two to a row; ``envs[i]`` is the env (the course) that played ``episodes[i]``."""
    from PIL import Image, ImageDraw

    count = len(episodes)
    if len(envs) != count:
        raise ValueError(f"draw: {count} episodes but {len(envs)} environments; give one env per episode")
    cols = min(count, 2)
    rows = (count + cols - 1) // cols
    width, height = PANEL
    image = Image.new("RGB", (width * cols, height * rows), "white")
    pen = ImageDraw.Draw(image)
    text = font(13)
    titles = []
    for i, (episode, env) in enumerate(zip(episodes, envs)):
        ox, oy = (i % cols) * width, (i // cols) * height
        course = env.course
        walls = np.asarray(course.walls, dtype=np.float64)
        lo = np.minimum(walls[:, :2], walls[:, 2:]).min(axis=0)
        hi = np.maximum(walls[:, :2], walls[:, 2:]).max(axis=0)
        scale = min((width - 2 * MARGIN) / max(hi[0] - lo[0], 1e-9),
                    (height - TITLE - 2 * MARGIN) / max(hi[1] - lo[1], 1e-9))
        cx = ox + width / 2 - scale * (lo[0] + hi[0]) / 2
        cy = oy + TITLE + (height - TITLE) / 2 + scale * (lo[1] + hi[1]) / 2

        def px(x, y):  # course units (y up) -> pixels (y down), equal aspect
            return cx + scale * x, cy - scale * y

        for g in course.gates:
            pen.line([px(g[0], g[1]), px(g[2], g[3])], fill=GATE, width=1)
        for w in walls:
            pen.line([px(w[0], w[1]), px(w[2], w[3])], fill=WALL, width=2)
        points = [px(t["x"], t["y"]) for t in episode.trace]
        if len(points) > 1:
            pen.line(points, fill=PATH, width=2, joint="curve")
        if points:
            x, y = points[0]
            pen.ellipse([x - 5, y - 5, x + 5, y + 5], fill=START)
        last = episode.info
        if last.get("crashed"):
            x, y = points[-1]
            pen.line([(x - 7, y - 7), (x + 7, y + 7)], fill=CRASH, width=4)
            pen.line([(x - 7, y + 7), (x + 7, y - 7)], fill=CRASH, width=4)
            status = f"crashed after {episode.steps} steps"
        elif last.get("finished"):
            status = f"{env.laps} laps in {episode.steps} steps"
        else:
            status = f"step cap after {episode.steps} steps"
        title = f"{course.name}: {status}, gates {last['progress']}/{last['required']}"
        titles.append(title)
        pen.text((ox + (width - pen.textlength(title, font=text)) / 2, oy + 4), title, fill="black", font=text)
    save(image, path, titles)
