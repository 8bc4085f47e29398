"""The vehicle game on pymunk, the world model of record.

A kinematic circle of radius 0.4 moves 0.3 per step (less than its radius,
so it cannot tunnel through a wall) among static pymunk segments. Each step
it goes straight or turns 30 degrees left or right first, so its heading is
always the start heading plus a multiple of 30 degrees. Five range sensors
look at +60, +30, 0, -30 and -60 degrees from the heading (left to right);
sensor i reads 1 when its ray, from the vehicle's centre out to
``sensor_range`` (2.0), meets a wall (``Space.segment_query_first``, the
vehicle's own shape filtered out). Touching a wall (``Space.shape_query``)
ends the episode. Progress is counted by gates (see ``course.py``); the
task is ``laps`` laps (2); a step cap of ``3 * laps * lap length / speed``
ends an episode that goes nowhere.

A ``VehicleEnv`` drives one course. Several courses (``--set course=oval,pillars``) are
the kernel's: the spec names ``course`` as the scenario option, so the kernel builds one
env per course and combines their fitness by its own ``aggregate`` (mean or min).

``start_jitter`` (metres) and ``heading_jitter`` (degrees) randomize the start: each
episode starts moved sideways (to the left of the course's start heading) by up to
``start_jitter`` either way and turned by up to ``heading_jitter`` either way, both drawn
uniformly from the episode's reset seed (``numpy.random.default_rng(seed)``, the offset
first). With either set the game is not deterministic: every generation meets new starts,
and held-out seeds (``--validation``, and ``test=``'s score) are starts never trained on.

``rollout_batch`` plays a whole population with the compiled kernel in
``fast.py``; ``tests/test_fast_path.py`` shows both give the same sensor
codes, crash step and progress, from jittered starts too.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Mapping

import numpy as np
import pymunk

from gaframe import Episode, Episodes, GaframeError, one_scenario
from gaframe_vehicle import course as courses
from gaframe_vehicle.components import RangeSensors, Steering, TwoRangeSensors
from gaframe_vehicle.fast import crosses

SENSOR_OFFSETS = (2, 1, 0, -1, -2)  # in 30-degree steps from the heading: left to right
TURNS = (0, 1, -1, 0)               # action code -> heading change in 30-degree steps
WALL, VEHICLE = 0b01, 0b10
#: Option limits: beyond them an episode runs for hours in the compiled path, which no signal stops.
MAX_LAPS, MAX_STEPS, MAX_SENSOR_RANGE = 100, 10_000_000, 50.0
MAX_HEADING_JITTER = 180.0


class Readings(tuple):
    """The five range-sensor bits (a plain tuple to ``range5``), and ``near``: the same five rays at
    half the sensor range, cast when asked, from the pose and on the course they were read on."""

    def __new__(cls, bits=(), env: VehicleEnv | None = None, x: float = 0.0, y: float = 0.0, j: int = 0,
                dirs: np.ndarray | None = None) -> Readings:
        self = super().__new__(cls, bits)
        self._pose = (env, x, y, j, dirs)  # (copied and pickled with the bits: a tuple subclass's __dict__)
        return self

    @property
    def near(self) -> tuple[int, ...]:
        env, x, y, j, dirs = self._pose
        return env._rays(x, y, j, dirs, env.sensor_range / 2)


def _number(value: Any, name: str, high: float, unit: str) -> float:
    if (isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value)
            or not 0 <= value <= high):
        raise GaframeError(f"vehicle: {name} must be a number of {unit} in [0, {high:g}] (0: no jitter), "
                           f"got {value!r}")
    return float(value)


class VehicleEnv:
    """One course, by built-in name or ``.course`` path. Several courses: the kernel builds one each."""

    def __init__(self, course: str = "pillars", laps: int = 2, speed: float = 0.3, radius: float = 0.4,
                 sensor_range: float = 2.0, max_steps: int = 0, start_jitter: float = 0.0,
                 heading_jitter: float = 0.0) -> None:
        if isinstance(laps, bool) or not isinstance(laps, int) or not 1 <= laps <= MAX_LAPS:
            raise GaframeError(f"vehicle: laps must be an integer in [1, {MAX_LAPS}], got {laps!r}")
        if isinstance(max_steps, bool) or not isinstance(max_steps, int) or not 0 <= max_steps <= MAX_STEPS:
            raise GaframeError(f"vehicle: max_steps must be an integer in [0, {MAX_STEPS:,}] (0: three laps' "
                               f"worth), got {max_steps!r}")
        if not (math.isfinite(sensor_range) and sensor_range <= MAX_SENSOR_RANGE):
            raise GaframeError(f"vehicle: sensor_range must be a number at most {MAX_SENSOR_RANGE:g} m, "
                               f"got {sensor_range!r}")
        if not 0 < speed < radius:
            raise GaframeError(f"vehicle: speed must be in (0, radius={radius}) so nothing tunnels "
                               f"through a wall, got {speed!r}")
        if not sensor_range > radius:
            raise GaframeError(f"vehicle: sensor_range must exceed the radius {radius}, got {sensor_range!r}")
        self.heading_jitter = _number(heading_jitter, "heading_jitter", MAX_HEADING_JITTER, "degrees")
        self.start_jitter = _number(start_jitter, "start_jitter", courses.MAX_COORDINATE, "metres")
        self.course = c = courses.load(one_scenario(course, "course", "vehicle"))
        self.label = f"course {c.name}"  # how reports name this scenario
        courses.validate(c, c.name, radius)
        if self.start_jitter:
            gap, wall = courses.clearance(c, self.start_jitter)
            if gap <= radius:
                low, high = 0.0, self.start_jitter  # the largest jitter that keeps clear, to say
                for _ in range(40):
                    mid = (low + high) / 2
                    low, high = (mid, high) if courses.clearance(c, mid)[0] > radius else (low, mid)
                raise GaframeError(f"vehicle: start_jitter={self.start_jitter:g} would start the vehicle within "
                                   f"its radius {radius:g} of wall {wall + 1} of course {c.name} (the start moves "
                                   f"sideways up to that far either way); at most {low:.3g} there")
        #: a jittered start makes each reset seed an episode of its own (the kernel reads this)
        self.deterministic = not (self.start_jitter or self.heading_jitter)
        self._rng = np.random.default_rng()  # the starts of resets without a seed
        self.laps, self.speed, self.radius, self.sensor_range = laps, float(speed), float(radius), float(sensor_range)
        self.cap = max_steps or math.ceil(3 * laps * c.lap_length / self.speed)
        self.required = laps * len(c.gates)
        self.dirs = self.course_dirs = c.directions()  # dirs: this episode's, turned by its heading jitter
        self.heading0 = float(c.start[2])  # this episode's start heading
        self.forward = c.gate_forward
        self.space = pymunk.Space()
        for w in c.walls:
            seg = pymunk.Segment(self.space.static_body, (w[0], w[1]), (w[2], w[3]), 0.0)
            seg.filter = pymunk.ShapeFilter(categories=WALL)
            self.space.add(seg)
        self.body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        self.shape = pymunk.Circle(self.body, self.radius)
        self.shape.filter = pymunk.ShapeFilter(categories=VEHICLE, mask=WALL)
        self.space.add(self.body, self.shape)
        self._ray_filter = pymunk.ShapeFilter(mask=pymunk.ShapeFilter.ALL_MASKS() ^ VEHICLE)
        self._grid: Any = None  # the batch path's wall grid and normals, built when first needed

    # -- Gymnasium-style API ----------------------------------------------------------------
    def start(self, seed: int | None) -> tuple[float, float, float]:
        """The episode's start (x, y, heading in degrees): the course's, jittered by the reset seed."""
        x, y, h = self.course.start
        if self.deterministic:
            return x, y, h
        rng = np.random.default_rng(seed) if seed is not None else self._rng
        u, v = rng.uniform(-1.0, 1.0, size=2)
        sx, sy = courses.sideways(self.course)
        return x + self.start_jitter * u * sx, y + self.start_jitter * u * sy, h + self.heading_jitter * v

    def _directions(self, heading: float) -> np.ndarray:
        return self.course_dirs if heading == self.course.start[2] else courses.directions(heading)

    def reset(self, *, seed: int | None = None, options: Mapping[str, Any] | None = None):
        x, y, h = self.start(seed)
        self.heading0, self.dirs = float(h), self._directions(h)
        self.body.position = (x, y)
        self.body.velocity = (0.0, 0.0)
        self.space.reindex_shapes_for_body(self.body)
        self.j = 0
        self.t = 0
        self.progress = 0
        self.crashed = self.finished = False
        self._trail = None  # what frame.py drew of this episode so far
        return self._sense(), self._info()

    def step(self, action: int):
        self.j = (self.j + int(action)) % 12
        d = self.dirs[self.j]
        px, py = self.body.position
        self.body.velocity = (self.speed * d[0], self.speed * d[1])
        self.space.step(1.0)
        qx, qy = self.body.position
        self.t += 1
        reward = 0.0
        k = self.progress % len(self.course.gates)
        f = self.forward[k]
        if crosses(px, py, qx, qy, *self.course.gates[k]) and (qx - px) * f[0] + (qy - py) * f[1] > 0.0:
            self.progress += 1
            reward = 1.0
        self.crashed = bool(self.space.shape_query(self.shape))
        self.finished = not self.crashed and self.progress >= self.required
        terminated = self.crashed or self.finished
        truncated = not terminated and self.t >= self.cap
        return self._sense(), reward, terminated, truncated, self._info()

    def _sense(self) -> Readings:
        x, y = self.body.position
        return Readings(self._rays(x, y, self.j, self.dirs, self.sensor_range), self, x, y, self.j, self.dirs)

    def _rays(self, x: float, y: float, j: int, dirs: np.ndarray, reach: float) -> tuple[int, ...]:
        bits = []
        for off in SENSOR_OFFSETS:
            d = dirs[(j + off) % 12]
            end = (x + reach * d[0], y + reach * d[1])
            bits.append(int(self.space.segment_query_first((x, y), end, 0.0, self._ray_filter) is not None))
        return tuple(bits)

    def _info(self) -> dict[str, Any]:
        x, y = self.body.position
        return {"x": float(x), "y": float(y), "heading": (self.heading0 + 30 * self.j) % 360,
                "progress": self.progress, "required": self.required,
                "crashed": self.crashed, "finished": self.finished}

    # -- fast path and pictures -------------------------------------------------------------
    def supports_batch(self, perception: Any, codec: Any) -> bool:
        """Does ``rollout_batch`` play exactly this perception with this codec?

        The compiled kernel computes the five range-sensor bits itself (``RangeSensors``:
        leftmost sensor most significant; ``TwoRangeSensors``: each at two ranges, told
        apart by the table's 1024 entries) and turns by ``TURNS`` (``Steering``), so it
        answers True only for those two classes themselves: ``type(...) is``, not
        ``isinstance``, because a subclass may perceive or decode differently and is then
        played by the reference path. Neither class has options; the codec's turns are
        compared too, in case an instance was given other ones. The kernel asks once,
        when it builds the problem.
        """
        return (type(perception) in (RangeSensors, TwoRangeSensors) and type(codec) is Steering
                and tuple(codec.decode(c) for c in range(len(TURNS))) == TURNS)

    behaviour_names = ("x", "y", "share of the laps driven", "crashed")

    def behaviour(self, episodes: Episodes) -> np.ndarray:
        """Where each episode ended (x and y scaled to [0, 1] across the course's bounds), how much of the
        laps it drove and whether it crashed, for engines that rank by behaviour (novelty, MAP-Elites)."""
        x0, y0, x1, y1 = self.course.bounds()
        info = episodes.info
        progress = np.asarray(info["progress"], dtype=np.float64) / np.asarray(info["required"], dtype=np.float64)
        return np.column_stack([np.clip((np.asarray(info["x"], dtype=np.float64) - x0) / max(x1 - x0, 1e-9), 0, 1),
                                np.clip((np.asarray(info["y"], dtype=np.float64) - y0) / max(y1 - y0, 1e-9), 0, 1),
                                np.clip(progress, 0.0, 1.0), np.asarray(info["crashed"], dtype=np.float64)])

    def rollout_batch(self, tables: np.ndarray, *, seed: int | None = None,
                      record_codes: bool = False) -> Episodes:
        from gaframe_vehicle.fast import announce_compile, simulate, wall_grid, wall_normals

        c = self.course
        if self._grid is None:  # one grid for every start heading within the jitter
            self._grid = (wall_grid(c.walls, self.sensor_range, self.radius, self.course_dirs,
                                    spread=math.radians(self.heading_jitter)), wall_normals(c.walls))
        grid, normals = self._grid
        n, entries = len(tables), np.shape(tables)[1]
        if entries not in (1 << RangeSensors.n, 1 << TwoRangeSensors.n):
            raise GaframeError(f"vehicle: the batch path plays tables of {1 << RangeSensors.n} or "
                               f"{1 << TwoRangeSensors.n} entries (range5, range5x2), got {entries}")
        ranges = np.array([self.sensor_range] if entries == 1 << RangeSensors.n
                          else [self.sensor_range, self.sensor_range / 2])
        x0, y0, h = self.start(seed)
        announce_compile()
        out = simulate(
            np.ascontiguousarray(tables, dtype=np.int64), c.walls, normals, grid, c.gates, self.forward,
            self._directions(h), float(x0), float(y0), self.speed, self.radius, ranges,
            np.array(SENSOR_OFFSETS, dtype=np.int64), np.array(TURNS, dtype=np.int64),
            self.required, self.cap, self.cap if record_codes else 0,
        )
        steps, progress, crashed, finished, xy, heading, visited, codes = out
        episodes = Episodes(
            steps=steps, reward=progress.astype(np.float64), terminated=crashed | finished,
            truncated=~(crashed | finished),
            info={"x": xy[:, 0], "y": xy[:, 1], "heading": (h + 30 * heading) % 360,
                  "progress": progress, "required": np.full(n, self.required), "crashed": crashed,
                  "finished": finished},
            visited=visited,
        )
        if record_codes:
            episodes.info["codes"] = codes  # type: ignore[assignment]
        return episodes

    def render(self) -> np.ndarray:
        """The current state as an (H, W, 3) uint8 frame: walls, gates, sensor rays (lit where they see a
        wall) and the vehicle. Drawn with numpy (``frame.py``); call it after ``reset``."""
        from gaframe_vehicle.frame import render

        return render(self)

    def draw(self, episodes: list[Episode], path: Path, envs: list[VehicleEnv] | None = None) -> None:
        """One panel per episode, on the course of its own env (``envs[i]`` played ``episodes[i]``)."""
        from gaframe_vehicle.picture import draw_trajectories

        draw_trajectories(episodes, Path(path), [self] * len(episodes) if envs is None else list(envs))
