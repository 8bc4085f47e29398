"""Writes the built-in .course files from centre lines (run from this folder).

Each course is a corridor of half-width w around a closed centre line driven
counter-clockwise; gates span the corridor at every few samples. Chicanes
and pillars are extra walls. Kept so the courses can be regenerated and
changed in one place; the package reads only the .course files.
"""

import math
from pathlib import Path

import numpy as np


def corridor(points, w, gates=24):
    p = np.asarray(points, dtype=float)
    tangent = np.roll(p, -1, axis=0) - np.roll(p, 1, axis=0)
    tangent /= np.linalg.norm(tangent, axis=1)[:, None]
    left = np.stack([-tangent[:, 1], tangent[:, 0]], axis=1)  # inward on a CCW loop
    inner, outer = p + w * left, p - w * left
    walls = []
    for ring in (inner, outer):
        for a, b in zip(ring, np.roll(ring, -1, axis=0)):
            walls.append((*a, *b))
    step = len(p) // gates
    gate_list = [(*inner[i], *outer[i]) for i in range(step // 2, len(p), step)][:gates]
    heading = math.degrees(math.atan2(tangent[0, 1], tangent[0, 0]))
    return walls, gate_list, (p[0, 0], p[0, 1], heading), p, left


def rectilinear(points, w, spacing):
    """A corridor of half-width w around a closed axis-aligned centre line (CCW), square corners."""
    p = np.asarray(points, dtype=float)
    n = len(p)
    d_in = p - np.roll(p, 1, axis=0)
    d_out = np.roll(p, -1, axis=0) - p
    unit = lambda d: d / np.linalg.norm(d, axis=1)[:, None]
    left = lambda d: np.stack([-d[:, 1], d[:, 0]], axis=1)
    shift = left(unit(d_in)) + left(unit(d_out))
    straight = np.all(np.isclose(unit(d_in), unit(d_out)), axis=1)
    shift[straight] = left(unit(d_out))[straight]
    walls = []
    for ring in (p + w * shift, p - w * shift):
        walls += [(*ring[i], *ring[(i + 1) % n]) for i in range(n)]
    gates = []
    for i in range(n):
        a, b = p[i], p[(i + 1) % n]
        length = np.linalg.norm(b - a)
        direction = (b - a) / length
        normal = np.array([-direction[1], direction[0]])
        count = max(1, int(round((length - 2 * w) / spacing)) + 1)
        for s in np.linspace(w, length - w, count):  # none inside a corner square
            c = a + s * direction
            gates.append((*(c + w * normal), *(c - w * normal)))
    d = p[1] - p[0]
    return walls, gates, (p[0, 0], p[0, 1], math.degrees(math.atan2(d[1], d[0])))


def ellipse(a, b, n=96):
    t = np.linspace(0, 2 * np.pi, n, endpoint=False) - np.pi / 2
    return np.stack([a * np.cos(t), b * np.sin(t)], axis=1)


def stadium(length, radius, n=120):
    """Straights of `length` joined by half circles, starting mid-bottom, CCW."""
    per = 2 * length + 2 * math.pi * radius
    out = []
    for s in np.linspace(0, per, n, endpoint=False):
        if s < length / 2:
            out.append((s, -radius))
        elif s < length / 2 + math.pi * radius:
            a = -math.pi / 2 + (s - length / 2) / radius
            out.append((length / 2 + radius * math.cos(a), radius * math.sin(a)))
        elif s < 1.5 * length + math.pi * radius:
            out.append((length / 2 - (s - length / 2 - math.pi * radius), radius))
        elif s < 1.5 * length + 2 * math.pi * radius:
            a = math.pi / 2 + (s - 1.5 * length - math.pi * radius) / radius
            out.append((-length / 2 + radius * math.cos(a), radius * math.sin(a)))
        else:
            out.append((-length / 2 + (s - 1.5 * length - 2 * math.pi * radius), -radius))
    return np.array(out)


def square(cx, cy, side):
    h = side / 2
    c = [(cx - h, cy - h), (cx + h, cy - h), (cx + h, cy + h), (cx - h, cy + h)]
    return [(*c[i], *c[(i + 1) % 4]) for i in range(4)]


def write(name, title, walls, gates, start):
    lines = [f"# {title}", f"name {name}", "start {:.4f} {:.4f} {:.4f}".format(*start)]
    lines += ["wall " + " ".join(f"{v:.4f}" for v in w) for w in walls]
    lines += ["gate " + " ".join(f"{v:.4f}" for v in g) for g in gates]
    Path("../gaframe_vehicle/courses", f"{name}.course").write_text("\n".join(lines) + "\n")


def main():
    walls, gates, start, _, _ = corridor(ellipse(11, 6.5), 2.6)
    write("oval", "an oval corridor 5.2 wide: the easiest course", walls, gates, start)

    walls, gates, start, p, left = corridor(stadium(18, 6.0), 3.0)
    # chicanes: blades from the outer and the inner wall, alternately, on both straights
    for i, side in ((112, -1), (8, 1), (52, -1), (68, 1)):
        base = p[i] - side * 3.0 * left[i]
        tip = p[i] - side * 0.6 * left[i]
        walls.append((*base, *tip))
    write("chicane", "a rounded rectangle with four chicane blades on the straights", walls, gates, start)

    walls, gates, start, p, left = corridor(ellipse(12, 7.5), 3.0)
    for k, i in enumerate(range(10, 96, 12)):
        c = p[i] + (1.3 if k % 2 else -1.3) * left[i]
        walls += square(c[0], c[1], 0.9)
    write("pillars", "an oval corridor 6 wide with pillars left and right of the centre", walls, gates, start)

    walls, gates, start = rectilinear(
        [(6, 2), (28, 2), (28, 18), (18, 18), (18, 8), (12, 8), (12, 18), (2, 18), (2, 2)], 2.0, spacing=3.0)
    write("hairpin", "a rectangle with a hairpin notch: down a dead-end finger, a U-turn, and back up; "
          "corridor 4 wide, square corners", walls, gates, start)

if __name__ == "__main__":
    main()
