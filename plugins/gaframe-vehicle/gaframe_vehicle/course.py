"""Courses: walls, a start pose and the gates that measure progress along a lap.

File format (``*.course``), one record per line, ``#`` starts a comment::

    name oval                       # optional
    start X Y HEADING_DEG           # exactly one: the vehicle's centre and heading
    wall X1 Y1 X2 Y2                # a static line segment (any number, at least one)
    gate X1 Y1 X2 Y2                # a progress gate across the corridor, in driving order

A lap is the gates crossed in order, each in the forward direction (the side
of the gate that faces the next gate's midpoint). Progress is the number of
gates crossed so; driving in circles where there is no gate earns nothing, and
crossing a gate again, or backwards, earns nothing. On load a course is
checked: the start is clear of every wall, there are at least three gates,
and the loop through the gates' midpoints (last back to first) crosses no
wall, so a lap exists.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gaframe import GaframeError, check_count, numbered_lines, read_data_file
from gaframe_vehicle.fast import crosses

#: A course's size limits, checked on load: the built-in ones span 40 m and hold at most 120 walls.
MAX_COORDINATE, MAX_WALLS, MAX_GATES = 200.0, 5000, 1000
BUILTIN = ("oval", "hairpin", "chicane", "pillars")  # in rising difficulty, as measured


@dataclass(frozen=True)
class Course:
    name: str
    walls: np.ndarray      # (S, 4) float64: x1 y1 x2 y2
    gates: np.ndarray      # (G, 4)
    start: tuple[float, float, float]  # x, y, heading in degrees

    @property
    def gate_forward(self) -> np.ndarray:
        """(G, 2): for each gate, a normal pointing towards the next gate."""
        g = self.gates
        mid = (g[:, :2] + g[:, 2:]) / 2
        nxt = np.roll(mid, -1, axis=0)
        d = g[:, 2:] - g[:, :2]
        normal = np.stack([-d[:, 1], d[:, 0]], axis=1)
        sign = np.sign(np.einsum("ij,ij->i", normal, nxt - mid))
        return normal * np.where(sign == 0, 1, sign)[:, None]

    @property
    def lap_length(self) -> float:
        mid = (self.gates[:, :2] + self.gates[:, 2:]) / 2
        return float(np.linalg.norm(np.roll(mid, -1, axis=0) - mid, axis=1).sum())

    def directions(self) -> np.ndarray:
        """(12, 2): unit headings start + j * 30 degrees, shared by both simulators."""
        return directions(self.start[2])

    def bounds(self) -> tuple[float, float, float, float]:
        xs = np.concatenate([self.walls[:, 0], self.walls[:, 2]])
        ys = np.concatenate([self.walls[:, 1], self.walls[:, 3]])
        return float(xs.min()), float(ys.min()), float(xs.max()), float(ys.max())


def directions(heading: float) -> np.ndarray:
    """(12, 2): unit headings ``heading + j * 30`` degrees (j = 0..11), shared by both simulators."""
    h = math.radians(heading)
    return np.array([[math.cos(h + j * math.pi / 6), math.sin(h + j * math.pi / 6)] for j in range(12)])


def sideways(course: Course) -> tuple[float, float]:
    """The unit vector to the left of the course's start heading: where ``start_jitter`` moves the start."""
    h = math.radians(course.start[2])
    return -math.sin(h), math.cos(h)


def clearance(course: Course, half_width: float) -> tuple[float, int]:
    """The least distance from the start line (the start moved up to ``half_width`` either way
    sideways) to a wall, and that wall's index: segment-to-segment distances, vectorized."""
    x, y, _ = course.start
    sx, sy = sideways(course)
    p = np.array([x - half_width * sx, y - half_width * sy])
    q = np.array([x + half_width * sx, y + half_width * sy])
    w = course.walls
    a, b = w[:, :2], w[:, 2:]

    def to_segments(pt, a, b):  # a point to each wall
        d = b - a
        t = np.clip(np.einsum("ij,ij->i", pt - a, d) / np.einsum("ij,ij->i", d, d), 0.0, 1.0)
        return np.hypot(*(pt - a - t[:, None] * d).T)

    def to_line(pts):  # each wall end to the start line
        d = q - p
        length2 = float(d @ d)
        t = np.clip(((pts - p) @ d) / length2, 0.0, 1.0) if length2 > 0 else np.zeros(len(pts))
        return np.hypot(*(pts - p - t[:, None] * d).T)

    dist = np.minimum.reduce([to_segments(p[None, :], a, b), to_segments(q[None, :], a, b), to_line(a), to_line(b)])
    cross = lambda o, u, v: (u[..., 0] - o[..., 0]) * (v[..., 1] - o[..., 1]) - (u[..., 1] - o[..., 1]) * (v[..., 0] - o[..., 0])  # noqa: E731
    meet = ((np.sign(cross(a, b, p[None, :])) * np.sign(cross(a, b, q[None, :])) < 0)
            & (np.sign(cross(p[None, :], q[None, :], a)) * np.sign(cross(p[None, :], q[None, :], b)) < 0))
    dist = np.where(meet, 0.0, dist)
    i = int(np.argmin(dist))
    return float(dist[i]), i


def point_segment_distance(px: float, py: float, seg: np.ndarray) -> float:
    ax, ay, bx, by = seg
    dx, dy = bx - ax, by - ay
    t = min(1.0, max(0.0, ((px - ax) * dx + (py - ay) * dy) / (dx * dx + dy * dy)))
    return math.hypot(px - ax - t * dx, py - ay - t * dy)


def parse(text: str, where: str) -> Course:
    name = Path(where).stem
    walls, gates, start = [], [], None
    for number, raw in numbered_lines(text):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        word, *rest = line.split()
        expected = {"wall": 4, "gate": 4, "start": 3, "name": 1}
        if word not in expected:
            raise GaframeError(f"{where}:{number}: unknown record {word!r}; records are start, wall, gate, name")
        if len(rest) != expected[word]:
            raise GaframeError(f"{where}:{number}: {word} takes {expected[word]} values, got {len(rest)}")
        if word == "name":
            name = rest[0]
            continue
        try:
            values = [float(v) for v in rest]
        except ValueError:
            raise GaframeError(f"{where}:{number}: {word} values must be numbers, got {' '.join(rest)!r}") from None
        if not all(math.isfinite(v) for v in values):
            raise GaframeError(f"{where}:{number}: {word} values must be finite")
        if max(abs(v) for v in (values if word != "start" else values[:2])) > MAX_COORDINATE:
            raise GaframeError(f"{where}:{number}: {word} coordinates must lie within ±{MAX_COORDINATE:g} m, "
                               f"got {' '.join(rest)}")
        if word == "start":
            if start is not None:
                raise GaframeError(f"{where}:{number}: a second start; a course has exactly one")
            start = tuple(values)
        else:
            if values[:2] == values[2:]:
                raise GaframeError(f"{where}:{number}: {word} has zero length")
            (walls if word == "wall" else gates).append(values)
    check_count(len(walls), MAX_WALLS, "walls", where)
    check_count(len(gates), MAX_GATES, "gates", where)
    if start is None:
        raise GaframeError(f"{where}: no start record (start X Y HEADING_DEG)")
    if not walls:
        raise GaframeError(f"{where}: no wall records")
    if len(gates) < 3:
        raise GaframeError(f"{where}: {len(gates)} gates; a lap needs at least 3")
    course = Course(name, np.array(walls, dtype=np.float64), np.array(gates, dtype=np.float64), start)  # type: ignore[arg-type]
    validate(course, where)
    return course


def validate(course: Course, where: str, radius: float = 0.4) -> None:
    """The start clear of every wall, and the loop through the gates' midpoints crossing none.

    Vectorized over walls and legs (in blocks, so memory stays small) with the arithmetic of
    ``point_segment_distance`` and ``crosses``, elementwise in float64; the first failure is
    reported. (The loop over walls and legs in Python was a fifth of a whole solved run.)
    """
    x, y, _ = course.start
    w = course.walls
    ax, ay, bx, by = w[:, 0], w[:, 1], w[:, 2], w[:, 3]
    dx, dy = bx - ax, by - ay
    t = np.minimum(1.0, np.maximum(0.0, ((x - ax) * dx + (y - ay) * dy) / (dx * dx + dy * dy)))
    near = np.flatnonzero(np.hypot(x - ax - t * dx, y - ay - t * dy) <= radius)
    if near.size:
        raise GaframeError(f"{where}: the start ({x:g}, {y:g}) is within the vehicle's radius "
                           f"{radius} of wall {near[0] + 1}")
    mid = (course.gates[:, :2] + course.gates[:, 2:]) / 2
    nxt = np.roll(mid, -1, axis=0)  # leg i: gate i -> gate i + 1 (the last back to the first)
    block = max(1, 1_000_000 // max(len(w), 1))
    for first in range(0, len(mid), block):
        p, q = mid[first:first + block, None, :], nxt[first:first + block, None, :]
        px, py = p[..., 0], p[..., 1]
        rx, ry = q[..., 0] - px, q[..., 1] - py
        denom = rx * dy - ry * dx
        with np.errstate(divide="ignore", invalid="ignore"):
            tt = ((ax - px) * dy - (ay - py) * dx) / denom
            uu = ((ax - px) * ry - (ay - py) * rx) / denom
        hit = (denom != 0.0) & (0.0 < tt) & (tt <= 1.0) & (0.0 <= uu) & (uu <= 1.0)
        legs = np.flatnonzero(hit.any(axis=1))
        if legs.size:
            i = first + int(legs[0])
            raise GaframeError(f"{where}: the lap is not closed: the way from gate {i + 1} to gate "
                               f"{(i + 1) % len(mid) + 1} runs through a wall")


def load(spec: str) -> Course:
    """A built-in course by name, or a ``.course`` file by path."""
    text, where = read_data_file(spec, package="gaframe_vehicle", folder="courses", suffix=".course",
                                 builtin=BUILTIN, what="course")
    return parse(text, where)
