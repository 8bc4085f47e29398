"""The elitist's path on a toy-text grid (FrozenLake, CliffWalking, Taxi): a run's ``trajectory.png``.

Drawn with Pillow, one panel per scenario, from the states the bridge records in each step's info
(``state``, the Discrete observation) while the elitist is replayed. A panel's title says how the
episode ended; the PNG's ``panels`` text chunk holds the titles as a JSON list.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

CELL = 40
TITLE = 42
WIDTH = 520  # at least: room for the title
MARGIN = 10
COLOURS = {"start": (160, 210, 160), "frozen": (225, 240, 250), "hole": (40, 60, 120), "goal": (240, 200, 60),
           "cliff": (200, 80, 70), "road": (245, 245, 245), "stop": (250, 230, 160)}
PATH = (220, 40, 40)
GRIDS = ("FrozenLake", "FrozenLake8x8", "CliffWalking", "CliffWalkingSlippery", "Taxi")


def _font(size: int) -> Any:
    from PIL import ImageFont

    try:
        return ImageFont.load_default(size=size)
    except (TypeError, OSError):  # Pillow without FreeType
        return ImageFont.load_default()


def grid_of(family: str, unwrapped: Any) -> tuple[list[list[str]], Any]:
    """The cells of the map (a kind per cell) and ``state -> (row, column)``."""
    if family.startswith("FrozenLake"):
        kinds = {"S": "start", "F": "frozen", "H": "hole", "G": "goal"}
        cells = [[kinds[c.decode() if isinstance(c, bytes) else c] for c in row] for row in unwrapped.desc]
        columns = len(cells[0])
        return cells, lambda s: divmod(int(s), columns)
    if family.startswith("CliffWalking"):
        rows, columns = unwrapped.shape
        cells = [["cliff" if unwrapped._cliff[r, c] else "road" for c in range(columns)] for r in range(rows)]
        cells[rows - 1][0], cells[rows - 1][columns - 1] = "start", "goal"
        return cells, lambda s: divmod(int(s), columns)
    # Taxi: 5 x 5 cells, the four stops; a state is (taxi row, taxi column, passenger, destination)
    cells = [["road"] * 5 for _ in range(5)]
    for r, c in unwrapped.locs:
        cells[r][c] = "stop"
    return cells, lambda s: tuple(list(unwrapped.decode(int(s)))[:2])


def ending(episode: Any, family: str, cells: list[list[str]], last: tuple[int, int]) -> str:
    kind = cells[last[0]][last[1]]
    if episode.terminated:
        if family.startswith("FrozenLake"):
            return "reached the goal" if kind == "goal" else "fell into a hole"
        return "reached the goal" if family.startswith("CliffWalking") else "delivered the passenger"
    return "cut at the step cap"


def draw_paths(env: Any, episodes: list[Any], path: str | Path, envs: list[Any] | None = None) -> None:
    """One panel per episode: the map, the states visited in order, and how the episode ended."""
    from PIL import Image, ImageDraw, PngImagePlugin

    envs = list(envs) if envs else [env] * len(episodes)
    panels, titles = [], []
    for game, episode in zip(envs, episodes):
        cells, where = grid_of(game.family, game.unwrapped)
        rows, columns = len(cells), len(cells[0])
        states = [step["state"] for step in episode.trace if "state" in step]
        spots = [where(s) for s in states] or [(0, 0)]
        image = Image.new("RGB", (max(WIDTH, columns * CELL + 2 * MARGIN), rows * CELL + TITLE + 2 * MARGIN), "white")
        pen = ImageDraw.Draw(image)
        for r in range(rows):
            for c in range(columns):
                x, y = MARGIN + c * CELL, MARGIN + TITLE + r * CELL
                pen.rectangle([x, y, x + CELL - 1, y + CELL - 1], fill=COLOURS[cells[r][c]], outline=(160, 160, 160))
        centres = [(MARGIN + c * CELL + CELL // 2, MARGIN + TITLE + r * CELL + CELL // 2) for r, c in spots]
        if len(centres) > 1:
            pen.line(centres, fill=PATH, width=4, joint="curve")
        for (x, y), colour in ((centres[0], (30, 120, 30)), (centres[-1], PATH)):
            pen.ellipse([x - 6, y - 6, x + 6, y + 6], fill=colour)
        title = (f"{game.label}: {episode.steps} steps, return {episode.reward:g}, "
                 f"{ending(episode, game.family, cells, spots[-1])}")
        pen.text((MARGIN, 4), f"{game.label}", fill=(0, 0, 0), font=_font(14))
        pen.text((MARGIN, 22), title.split(": ", 1)[1], fill=(0, 0, 0), font=_font(14))
        panels.append(image)
        titles.append(title)
    width = max(p.width for p in panels)
    sheet = Image.new("RGB", (width, sum(p.height for p in panels)), "white")
    y = 0
    for panel in panels:
        sheet.paste(panel, (0, y))
        y += panel.height
    info = PngImagePlugin.PngInfo()
    info.add_text("panels", json.dumps(titles))
    sheet.save(path, format="PNG", pnginfo=info)


# -- any other environment: the return over each episode, and the first and last frames --------------
CHART = (560, 260)
LINES = [(40, 90, 200), (200, 80, 40), (40, 150, 60), (150, 60, 170)]


def _returns_chart(episodes: list[Any], labels: list[str]) -> Any:
    """The return accumulated step by step, one line per episode (each step's ``last_reward``)."""
    from PIL import Image, ImageDraw

    width, height = CHART
    left, right, top, bottom = 64, 16, 34, 36
    image = Image.new("RGB", (width, height), "white")
    pen = ImageDraw.Draw(image)
    curves = []
    for episode in episodes:
        rewards = [float(step.get("last_reward", 0.0)) for step in episode.trace[1:]]
        total, curve = 0.0, [0.0]
        for reward in rewards:
            total += reward
            curve.append(total)
        curves.append(curve)
    longest = max(max(len(c) for c in curves) - 1, 1)
    low = min(min(c) for c in curves)
    high = max(max(c) for c in curves)
    if high == low:
        high, low = high + 1.0, low - 1.0
    x = lambda i: left + (width - left - right) * i / longest  # noqa: E731
    y = lambda v: top + (height - top - bottom) * (high - v) / (high - low)  # noqa: E731
    pen.rectangle([left, top, width - right, height - bottom], outline=(170, 170, 170))
    if low < 0 < high:
        pen.line([(left, y(0.0)), (width - right, y(0.0))], fill=(210, 210, 210))
    for i, curve in enumerate(curves):
        points = [(x(t), y(v)) for t, v in enumerate(curve)]
        pen.line(points if len(points) > 1 else points * 2, fill=LINES[i % len(LINES)], width=2)
    font = _font(12)
    pen.text((4, top - 6), f"{high:g}", fill=(0, 0, 0), font=font)
    pen.text((4, height - bottom - 8), f"{low:g}", fill=(0, 0, 0), font=font)
    pen.text((left, height - bottom + 6), "0", fill=(0, 0, 0), font=font)
    pen.text((width - right - 60, height - bottom + 6), f"step {longest}", fill=(0, 0, 0), font=font)
    pen.text((left, 8), "return over each episode of the elitist: " + "; ".join(labels), fill=(0, 0, 0),
             font=_font(13))
    return image


def _frame(frame: Any, height: int, caption: str) -> Any:
    from PIL import Image, ImageDraw

    import numpy as np

    image = Image.fromarray(np.asarray(frame, dtype=np.uint8)[..., :3])
    image = image.resize((max(1, round(image.width * height / image.height)), height))
    framed = Image.new("RGB", (image.width, height + 24), "white")
    framed.paste(image, (0, 24))
    ImageDraw.Draw(framed).text((4, 4), caption, fill=(0, 0, 0), font=_font(13))
    return framed


def draw_returns(label: str, episodes: list[Any], path: str | Path, frames: list[tuple[Any, Any]] | None) -> None:
    """``trajectory.png`` of a bridge run that is no toy-text grid: the return over each drawn episode and,
    where the environment renders ``rgb_array`` frames, the first and the last frame of each."""
    from PIL import Image, ImageDraw, PngImagePlugin

    labels = [f"{e.reward:g} in {e.steps} steps" for e in episodes]
    parts = [_returns_chart(episodes, labels)]
    for i, pair in enumerate(frames or []):
        first, last = (_frame(f, 220, f"{which} frame, episode {i + 1}") for f, which in zip(pair, ("first", "last")))
        row = Image.new("RGB", (first.width + last.width + 10, max(first.height, last.height)), "white")
        row.paste(first, (0, 0))
        row.paste(last, (first.width + 10, 0))
        parts.append(row)
    width = max(p.width for p in parts) + 2 * MARGIN
    sheet = Image.new("RGB", (width, sum(p.height for p in parts) + TITLE + MARGIN * (len(parts) + 1)), "white")
    ImageDraw.Draw(sheet).text((MARGIN, 10), label, fill=(0, 0, 0), font=_font(16))
    y = TITLE
    for part in parts:
        sheet.paste(part, (MARGIN, y))
        y += part.height + MARGIN
    info = PngImagePlugin.PngInfo()
    info.add_text("returns", json.dumps([float(e.reward) for e in episodes]))
    info.add_text("frames", str(len(frames or [])))
    sheet.save(path, format="PNG", pnginfo=info)
