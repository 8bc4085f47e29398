"""``gaframe replay``: watch a run's elitist play, and the moments that explain it.

The elitist plays every scenario of the run's game with the seed it earned its fitness
with, exactly as ``gaframe eval`` and ``elitist.json`` saw it (``Task.play``). The
episodes are then played once more through the same ``gaframe.rollout``, the game's
``render()`` called after ``reset`` and after every step: Gymnasium's ``rgb_array``
convention, an (H, W, 3) uint8 array of the current state. The replay checks that this
second playing is the recorded episode (same steps, same last info), so every frame is
a state the recorded episode went through.

- The animation (``--out FILE.gif``, Pillow; ``FILE.mp4``, imageio-ffmpeg, the
  ``video`` extra) holds, for each scenario, one frame after ``reset`` and one after
  every ``--stride``-th step, the last step always included: ``steps + 1`` frames a
  scenario with the default stride 1. Above each frame a caption band names the
  scenario, the step and the action played; the last frame of a scenario, held one
  second, gives its fitness. The game's frame sits at the band's left edge, on a white
  canvas as large as the largest frame of the run.
- The filmstrip (``--filmstrip FILE.png``): panels of chosen moments of each scenario's
  episode, one row per scenario. The game chooses them with an optional
  ``replay_moments(episode) -> [(frame index, caption), ...]`` (frame index 0 is the
  state after ``reset``, i the state after step i); a game without it gets six evenly
  spaced moments.

Nothing here imports Pillow, imageio or a game until the command runs.
"""

from __future__ import annotations

import contextlib
import os
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import click
import numpy as np

from gaframe.contract.errors import GaframeError, PluginError

BAND = 16                 # caption band above each frame, pixels
HOLD_SECONDS = 1.0        # the last frame of each scenario
WHITE = (255, 255, 255)
ANIMATIONS = (".gif", ".mp4")


# -- playing ---------------------------------------------------------------------------------------------
class _Recording:
    """Wraps a game (and the perception) for one replayed episode: renders after reset and every step.

    ``gaframe.rollout`` plays it exactly as it plays the game itself; the wrapper only
    watches. Every state is rendered, kept or not (a game may draw what it remembers
    from the frames before, as the maze's and the platformer's trails);
    ``sink(index, frame, action_code)`` gets each.
    """

    def __init__(self, env: Any, table: np.ndarray, sink: Callable[[int, np.ndarray, int | None], None],
                 who: str) -> None:
        self.env, self.table, self.sink, self.who = env, table, sink, who
        self.index = 0
        self.entry = -1
        self.position = 0

    def perceive(self, perception: Any) -> Callable[[Any], Any]:
        def perceived(observation: Any) -> Any:
            code = perception(observation)
            self.entry, self.position = int(code), 0
            return code
        return perceived

    def reset(self, **kwargs: Any) -> Any:
        out = self.env.reset(**kwargs)
        self.index = 0
        self._frame(None)
        return out

    def step(self, action: Any) -> Any:
        code = int(self.table[self.entry][self.position]) if self.entry >= 0 else None
        self.position += 1
        out = self.env.step(action)
        self.index += 1
        self._frame(code)
        return out

    def _frame(self, code: int | None) -> None:
        self.sink(self.index, rendered(self.env, self.who), code)


def _game(who: str, during: str, call: Callable[..., Any], *args: Any, **kwargs: Any) -> Any:
    """``call(*args, **kwargs)`` on the game: what it raises is the game's one-line error, named ``who``."""
    try:
        return call(*args, **kwargs)
    except GaframeError:
        raise
    except Exception as exc:  # noqa: BLE001 - a game's bug, reported as the game's
        from gaframe.contract.checks import raised

        raise raised("environment", exc, during).named(who) from exc


def rendered(env: Any, who: str) -> np.ndarray:
    """``env.render()``, checked: what it raised, or a frame of the wrong kind, as the game's one-line error."""
    return checked_frame(_game(who, " in render()", env.render), who)


def checked_moments(env: Any, episode: Any, who: str) -> list[tuple[int, str]]:
    """``env.replay_moments(episode)``, checked: a non-empty list of (frame index within the episode, caption)."""
    moments = _game(who, " in replay_moments",
                    lambda: [(int(i), str(text)) for i, text in env.replay_moments(episode)])
    if not moments or not all(0 <= i <= episode.steps for i, _ in moments):
        raise PluginError("environment", f"replay_moments gave frame indices {[i for i, _ in moments]}; they "
                                         f"must be a non-empty list within [0, {episode.steps}]", who)
    return moments


def checked_frame(frame: Any, who: str) -> np.ndarray:
    """A frame as render() must give it: an (H, W, 3) uint8 array (Gymnasium's rgb_array)."""
    if not isinstance(frame, np.ndarray) or frame.ndim != 3 or frame.shape[2] != 3 or frame.dtype != np.uint8 \
            or not frame.shape[0] or not frame.shape[1]:
        shown = (f"an array of shape {frame.shape} and dtype {frame.dtype}" if isinstance(frame, np.ndarray)
                 else f"{type(frame).__name__} {frame!r:.60}")
        raise PluginError("environment", f"render() returned {shown}; it must return an (H, W, 3) uint8 array "
                                         f"(Gymnasium's rgb_array)", who)
    return frame


@dataclass
class Scene:
    """One scenario's recorded episode and what the replay keeps of it."""

    name: str
    env: Any
    options: Any
    seed: int
    episode: Any
    fitness: float
    kept: list[int] = field(default_factory=list)          # frame indices the animation holds
    moments: list[tuple[int, str]] = field(default_factory=list)
    stills: dict[int, np.ndarray] = field(default_factory=dict)


def kept_indices(steps: int, stride: int) -> list[int]:
    """Frame indices of one scenario: 0, stride, 2 stride, ... and always the last (``steps``)."""
    kept = list(range(0, steps + 1, stride))
    if kept[-1] != steps:
        kept.append(steps)
    return kept


class Replay:
    """A run directory's elitist, ready to be replayed scenario by scenario."""

    def __init__(self, run_dir: str | Path) -> None:
        from gaframe.runtime.run import Run

        run = Run.load(run_dir)
        if run.best_genome is None:
            raise GaframeError(f"{run_dir}: the run has no elitist yet (no generation finished)")
        self.run_dir = Path(run_dir)
        self.task = run.task
        self.env_label = self.task.who("environment")
        self.bits = run.best_genome
        self.table = self.task.layout.decode(self.bits)
        self.seed = run.best_seed
        for env in self.task.envs:
            if not callable(getattr(env, "render", None)):
                raise GaframeError(f"{self.env_label} has no render(): to replay it, give the game a method "
                                   f"render(self) returning the current state as an (H, W, 3) uint8 numpy array "
                                   f"(Gymnasium's rgb_array), called after reset and after each step")
        episodes = self.task.play(self.bits, self.seed)
        fitness = self.task.scenario_fitness(episodes)
        per = self.task.episodes_per_scenario
        seeds = self.task.seeds(self.seed)
        self.scenes = []
        for s in range(self.task.scenarios):  # the first episode of each scenario: what eval and trajectory.png show
            env, options, _ = self.task._on(s)
            self.scenes.append(Scene(self.task.scenario_name(s), env, options, seeds[s * per][1], episodes[s * per],
                                     fitness[s]))

    # -- what each scene holds --------------------------------------------------------------------------
    def plan(self, stride: int, filmstrip: bool) -> None:
        for scene in self.scenes:
            scene.kept = kept_indices(scene.episode.steps, stride)
            if filmstrip:
                scene.moments = self._moments(scene)

    def _moments(self, scene: Scene) -> list[tuple[int, str]]:
        choose = getattr(scene.env, "replay_moments", None)
        steps = scene.episode.steps
        if choose is None:
            picks = sorted(set(np.linspace(0, steps, min(6, steps + 1)).round().astype(int).tolist()))
            return [(i, "") for i in picks]
        return checked_moments(scene.env, scene.episode, self.env_label)

    @property
    def frames(self) -> int:
        return sum(len(scene.kept) for scene in self.scenes)

    def play(self, on_frame: Callable[[Scene, int, np.ndarray, int | None], None]) -> None:
        """Play every scene again, rendering; ``on_frame(scene, index, frame, code)`` gets each kept frame."""
        from gaframe.runtime.rollout import rollout

        for scene in self.scenes:
            kept = set(scene.kept)
            stills = {i for i, _ in scene.moments}

            def sink(index: int, frame: np.ndarray, code: int | None, scene: Scene = scene) -> None:
                if index in stills:
                    scene.stills[index] = frame.copy()
                if index in kept:
                    on_frame(scene, index, frame, code)

            recording = _Recording(scene.env, self.table, sink, self.env_label)
            try:
                again = rollout(recording, recording.perceive(self.task.perception), self.table, self.task.codec,
                                seed=scene.seed, options=scene.options, record=False)
            except PluginError as exc:
                raise exc.named(self.env_label) from exc.__cause__
            if again.steps != scene.episode.steps or again.info != scene.episode.info:
                raise PluginError("environment", f"{scene.name}: playing the elitist again with the same seed gave "
                                                 f"{again.steps} steps (last info {again.info}), the recorded "
                                                 f"episode {scene.episode.steps} ({scene.episode.info}); a replay "
                                                 f"needs reset(seed=...) to repeat an episode", self.env_label)

    def action_name(self, code: int | None) -> str:
        names = list(getattr(self.task.codec, "names", []))
        if code is None:
            return ""
        return names[code] if code < len(names) else f"code {code}"


# -- drawing ---------------------------------------------------------------------------------------------
def _pil() -> Any:
    try:
        from PIL import Image, ImageDraw, ImageFont
    except ImportError:
        raise GaframeError("gaframe replay needs Pillow: pip install 'gaframe[replay]'") from None
    return Image, ImageDraw, ImageFont


def captioned(frame: np.ndarray, text: str, size: tuple[int, int] | None = None) -> np.ndarray:
    """The frame under a white caption band of BAND pixels, at the left of a white canvas of ``size`` (H, W)."""
    Image, ImageDraw, ImageFont = _pil()
    h, w = frame.shape[:2]
    height, width = size or (h, w)
    canvas = np.full((BAND + height, width, 3), WHITE, np.uint8)
    canvas[BAND:BAND + h, :w] = frame
    image = Image.fromarray(canvas)
    draw = ImageDraw.Draw(image)
    draw.fontmode = "1"  # no antialiasing: the text adds two colours, not a ramp
    draw.text((4, 2), text, fill=(0, 0, 0), font=ImageFont.load_default())
    return np.asarray(image)


class _Gif:
    """Frames as palette images: one shared palette, exact while the run's frames have at most 256 colours
    (every built-in game's do); a frame beyond that gets Pillow's own palette of 256."""

    def __init__(self, path: Path, fps: float) -> None:
        self.path, self.fps = path, fps
        self.images: list[Any] = []
        self.durations: list[int] = []
        self.lookup = np.full(1 << 24, -1, np.int16)  # 0xRRGGBB -> palette index
        self.palette: list[int] = []

    def add(self, frame: np.ndarray, seconds: float) -> None:
        Image, _, _ = _pil()
        wide = frame.astype(np.uint32)
        keys = (wide[..., 0] << 16) | (wide[..., 1] << 8) | wide[..., 2]
        index = self.lookup[keys]
        if index.min() < 0:
            new = np.unique(keys[index < 0])
            if len(self.palette) + len(new) <= 256:
                self.lookup[new] = np.arange(len(self.palette), len(self.palette) + len(new))
                self.palette.extend(int(k) for k in new)
                index = self.lookup[keys]
        if index.min() < 0:
            image = Image.fromarray(frame).quantize(256, method=Image.Quantize.MAXCOVERAGE)
        else:
            image = Image.frombytes("P", (frame.shape[1], frame.shape[0]), index.astype(np.uint8).tobytes())
            flat = [c for k in self.palette for c in (k >> 16, (k >> 8) & 255, k & 255)]
            image.putpalette(flat + [0] * (768 - len(flat)))
        self.images.append(image)
        self.durations.append(int(round(seconds * 1000)))

    def close(self) -> None:
        first, *rest = self.images
        first.save(self.path, format="GIF", save_all=True, append_images=rest, duration=self.durations, loop=0,
                   disposal=1)


class _Mp4:
    def __init__(self, path: Path, fps: float, size: tuple[int, int]) -> None:
        try:
            import imageio_ffmpeg
        except ImportError:
            raise GaframeError("writing .mp4 needs imageio-ffmpeg: pip install 'gaframe[video]' (or write a .gif)") \
                from None
        self.fps = fps
        self.size = size  # (H, W), even
        self.writer = imageio_ffmpeg.write_frames(str(path), (size[1], size[0]), fps=fps, codec="libx264",
                                                  pix_fmt_out="yuv420p", macro_block_size=1, quality=8,
                                                  ffmpeg_log_level="error")
        self.writer.send(None)

    def add(self, frame: np.ndarray, seconds: float) -> None:
        padded = np.full((*self.size, 3), WHITE, np.uint8)
        padded[:frame.shape[0], :frame.shape[1]] = frame
        for _ in range(max(1, int(round(seconds * self.fps)))):
            self.writer.send(np.ascontiguousarray(padded))

    def close(self) -> None:
        self.writer.close()


def write_filmstrip(replay: Replay, path: Path) -> None:
    """Each scene's moments as captioned panels, one row per scene (wrapped to at most ~1600 pixels)."""
    Image, _, _ = _pil()
    rows: list[np.ndarray] = []
    for scene in replay.scenes:
        panels = [captioned(scene.stills[i], f"{scene.name}  step {i}/{scene.episode.steps}" +
                            (f": {text}" if text else "")) for i, text in scene.moments]
        h = max(p.shape[0] for p in panels)
        w = max(p.shape[1] for p in panels)
        per_row = max(1, min(len(panels), 1600 // (w + 6)))
        per_row = -(-len(panels) // -(-len(panels) // per_row))  # rows as even as they can be
        for start in range(0, len(panels), per_row):
            strip = np.full((h + 6, per_row * (w + 6), 3), WHITE, np.uint8)
            for j, panel in enumerate(panels[start:start + per_row]):
                strip[3:3 + panel.shape[0], 3 + j * (w + 6):3 + j * (w + 6) + panel.shape[1]] = panel
            rows.append(strip)
    width = max(r.shape[1] for r in rows)
    sheet = np.full((sum(r.shape[0] for r in rows), width, 3), WHITE, np.uint8)
    y = 0
    for r in rows:
        sheet[y:y + r.shape[0], :r.shape[1]] = r
        y += r.shape[0]
    Image.fromarray(sheet).save(path, format="PNG", optimize=True)


def _shareable(path: Path) -> None:
    """The mode a new file gets from the umask (the temporary file beside it was made private)."""
    mask = os.umask(0)
    os.umask(mask)
    os.chmod(path, 0o666 & ~mask)


# -- the command -----------------------------------------------------------------------------------------
def replay(run_dir: str | Path, out: str | Path | None = None, *, fps: float = 25.0, stride: int = 1,
           filmstrip: str | Path | None = None, progress: bool | None = None) -> list[Path]:
    """Write the animation (and the filmstrip); returns the files written. See the module docstring.

    Each file is written beside its name and linked into place at the end, so an existing
    file is never replaced, not even one made meanwhile, and a failure leaves nothing.
    """
    from gaframe.runtime.directory import RunDirectory, new_file, writing_new

    if not fps > 0:
        raise GaframeError(f"--fps must be > 0, got {fps}")
    if stride < 1:
        raise GaframeError(f"--stride must be >= 1, got {stride}")
    RunDirectory.open(run_dir)  # a missing or damaged run directory: its own one line
    if out is None and filmstrip is None:
        out = Path(run_dir) / "replay.gif"
    animation = new_file(out, ANIMATIONS, "--out") if out is not None else None
    still = new_file(filmstrip, (".png",), "--filmstrip") if filmstrip is not None else None
    if animation is not None and still is not None and animation.resolve() == still.resolve():
        raise GaframeError("--out and --filmstrip name the same file")
    _pil()
    rep = Replay(run_dir)
    rep.plan(stride, still is not None)
    sizes = []
    for scene in rep.scenes:  # the canvas: the largest frame (render after reset; a game's frame keeps its size)
        _game(rep.env_label, " in reset", scene.env.reset, seed=scene.seed, options=scene.options)
        sizes.append(rendered(scene.env, rep.env_label).shape[:2])
    size = (max(s[0] for s in sizes), max(s[1] for s in sizes))
    with contextlib.ExitStack() as files:
        writer: Any = None
        if animation is not None:
            temporary = files.enter_context(writing_new(animation, "--out"))
            if animation.suffix.lower() == ".mp4":
                writer = _Mp4(temporary, fps, (BAND + size[0] + (BAND + size[0]) % 2, size[1] + size[1] % 2))
            else:
                writer = _Gif(temporary, fps)
        live = sys.stderr.isatty() if progress is None else progress
        bar = click.progressbar(length=rep.frames, label=f"writing {animation}", file=sys.stderr) \
            if live and writer is not None else None

        def on_frame(scene: Scene, index: int, frame: np.ndarray, code: int | None) -> None:
            if writer is None:
                return
            steps = scene.episode.steps
            text = f"{scene.name}  step {index}/{steps}"
            if code is not None:
                text += f"  {rep.action_name(code)}"
            last = index == steps
            if last:
                text += f"  fitness {scene.fitness:.4f}"
            writer.add(captioned(frame, text, size), HOLD_SECONDS if last else 1.0 / fps)
            if bar is not None:
                bar.update(1)

        if bar is not None:
            files.enter_context(bar)
        try:
            rep.play(on_frame)
        except BaseException:
            if isinstance(writer, _Mp4):  # end the encoder; the file it wrote goes with writing_new
                with contextlib.suppress(Exception):
                    writer.close()
            raise
        if writer is not None:
            writer.close()
            _shareable(temporary)
        if still is not None:
            temporary = files.enter_context(writing_new(still, "--filmstrip"))
            write_filmstrip(rep, temporary)
            _shareable(temporary)
    written = [path for path in (animation, still) if path is not None]
    from gaframe.runtime.tracking import attach

    attach(Path(run_dir), written)  # a tracked run's MLflow record gets its animation too
    return written


@click.command(name="replay")
@click.argument("run_dir", type=click.Path(file_okay=False))
@click.option("--out", type=click.Path(dir_okay=False), default=None,
              help="Animation to write, .gif or .mp4 (must not exist).  [default: RUN/replay.gif, unless only "
                   "--filmstrip is given]")
@click.option("--fps", type=float, default=25.0, show_default=True, help="Frames a second.")
@click.option("--stride", type=int, default=1, show_default=True,
              help="Keep every N-th step's frame (the first and the last always).")
@click.option("--filmstrip", type=click.Path(dir_okay=False), default=None,
              help="Also write a PNG of the moments the game picks (a move back and its jump, each maze item).")
def replay_command(run_dir: str, out: str | None, fps: float, stride: int, filmstrip: str | None) -> None:
    """Play the elitist on every scenario and write an animation of the game's render() frames."""
    for path in replay(run_dir, out, fps=fps, stride=stride, filmstrip=filmstrip):
        click.echo(f"wrote {path}")
