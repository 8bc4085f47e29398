"""`gaframe replay`: real runs of the built-in games, replayed to real GIF, mp4 and PNG files.

The expected frames come from the game itself: the run's recorded episodes
(``open_run(...).elitist.play()``) played once more by ``gaframe.rollout`` on a game
that renders after reset and after every step; the animation's first and last frame
of each scenario must be those renders, and the states they show the recorded
episode's first and last.
"""

from __future__ import annotations

import os
import stat
import subprocess
import sys

import numpy as np
import pytest

from gaframe import rollout
from gaframe.api import open_run
from gaframe.tools.replay import BAND, kept_indices

PIL = pytest.importorskip("PIL.Image")


class Rendering:
    """A game that renders after reset and after every step, as a Gymnasium rgb_array loop would.

    ``frames`` holds the renders of the states in ``keep`` (all when None), by state index.
    """

    def __init__(self, env, keep=None):
        self.env, self.keep, self.frames, self.index = env, keep, {}, 0

    def _render(self):
        frame = self.env.render()
        if self.keep is None or self.index in self.keep:
            self.frames[self.index] = frame.copy()

    def reset(self, **kwargs):
        out = self.env.reset(**kwargs)
        self.index = 0
        self._render()
        return out

    def step(self, action):
        out = self.env.step(action)
        self.index += 1
        self._render()
        return out


def expected(run_dir, keep=None):
    """Per scenario: the recorded episode, and the renders of its states (frame i = after step i).

    ``keep(steps)`` says which states' renders to hold (all when None).
    """
    result = open_run(run_dir)
    task = result._run.task
    played = result.elitist.play()
    out = []
    for s, (episode, (_, seed)) in enumerate(zip(played.episodes, task.seeds(result._run.best_seed))):
        env, options, _ = task._on(s)
        rendering = Rendering(env, None if keep is None else set(keep(episode.steps)))
        again = rollout(rendering, task.perception, result.elitist.table, task.codec, seed=seed, options=options,
                        record=True)
        assert again.trace == episode.trace  # the same states, step for step
        out.append((episode, rendering.frames))
    return out


def gif_frame(image, i):
    image.seek(i)
    return np.asarray(image.convert("RGB"))


def crop(frame, like):
    h, w = like.shape[:2]
    return frame[BAND:BAND + h, :w]


@pytest.fixture(scope="module")
def platformer_run(tmp_path_factory):
    """A real run on two levels (one scenario after the other in the animation), episodes of at most 300 ticks."""
    from gaframe.testing import invoke

    out = tmp_path_factory.mktemp("replay") / "platformer"
    result = invoke("run", "--env", "platformer", "--set", "level=default,gaps", "--set", "max_ticks=300",
                    "--seed", "1", "--generations", "4", "--out", out, "--quiet")
    assert result.code == 0, result.err
    return out


@pytest.fixture(scope="module")
def maze_run(tmp_path_factory):
    from gaframe.testing import invoke

    out = tmp_path_factory.mktemp("replay") / "maze"
    result = invoke("run", "--env", "maze", "--seed", "1", "--out", out, "--quiet")
    assert result.code == 0, result.err
    return out


def test_the_gif_holds_every_state_of_every_scenario_first_and_last_as_rendered(platformer_run, gaframe):
    code, printed, err = gaframe("replay", platformer_run)
    assert code == 0, err
    assert printed.strip() == f"wrote {platformer_run / 'replay.gif'}"
    assert err == ""  # no progress bar when stderr is not a terminal
    mask = os.umask(0)
    os.umask(mask)
    assert stat.S_IMODE((platformer_run / "replay.gif").stat().st_mode) == 0o666 & ~mask  # as any new file
    assert not [p for p in platformer_run.iterdir() if p.name.startswith(".")]  # no temporary file left
    gif = PIL.open(platformer_run / "replay.gif")
    scenes = expected(platformer_run, keep=lambda steps: (0, steps))
    assert len(scenes) == 2
    assert gif.n_frames == sum(episode.steps + 1 for episode, _ in scenes)
    start = 0
    for episode, renders in scenes:
        first, last = gif_frame(gif, start), gif_frame(gif, start + episode.steps)
        assert np.array_equal(crop(first, renders[0]), renders[0])
        assert np.array_equal(crop(last, renders[episode.steps]), renders[episode.steps])
        assert not np.array_equal(renders[0], renders[episode.steps])
        start += episode.steps + 1
    # the states the frames show: the recorded episode's first and last (the character's x and y)
    (episode, _), _ = scenes
    assert episode.trace[0]["x"] < episode.trace[-1]["x"] == episode.info["x"]


def test_a_stride_keeps_every_nth_state_and_the_last(platformer_run, gaframe, tmp_path):
    target = tmp_path / "strided.gif"
    assert gaframe("replay", platformer_run, "--out", target, "--stride", "7", "--fps", "10").code == 0
    gif = PIL.open(target)
    scenes = expected(platformer_run, keep=lambda steps: (7, steps))
    assert gif.n_frames == sum(len(kept_indices(e.steps, 7)) for e, _ in scenes)
    episode, renders = scenes[0]
    count = len(kept_indices(episode.steps, 7))
    assert np.array_equal(crop(gif_frame(gif, 1), renders[7]), renders[7])
    assert np.array_equal(crop(gif_frame(gif, count - 1), renders[episode.steps]), renders[episode.steps])
    gif.seek(1)
    assert gif.info["duration"] == 100  # 10 frames a second
    gif.seek(count - 1)
    assert gif.info["duration"] == 1000  # the last of a scenario held a second


def test_kept_indices():
    assert kept_indices(10, 1) == list(range(11))
    assert kept_indices(10, 5) == [0, 5, 10]
    assert kept_indices(10, 4) == [0, 4, 8, 10]
    assert kept_indices(0, 3) == [0]


def test_an_existing_file_is_never_overwritten(platformer_run, gaframe, tmp_path):
    target = tmp_path / "taken.gif"
    target.write_bytes(b"mine")
    code, printed, err = gaframe("replay", platformer_run, "--out", target)
    assert code == 2 and err.count("\n") == 1 and "already exists" in err and printed == ""
    assert target.read_bytes() == b"mine"
    still = tmp_path / "taken.png"
    still.write_bytes(b"mine too")
    code, _, err = gaframe("replay", platformer_run, "--filmstrip", still)
    assert code == 2 and "already exists" in err and still.read_bytes() == b"mine too"


@pytest.mark.parametrize("option,name,message", [
    ("--out", "replay.png", "must end in .gif or .mp4"),
    ("--out", "replay", "must end in .gif or .mp4"),
    ("--filmstrip", "strip.gif", "must end in .png"),
    ("--fps", "0", "--fps must be > 0"),
    ("--stride", "0", "--stride must be >= 1"),
])
def test_bad_options_get_one_line_and_write_nothing(platformer_run, gaframe, tmp_path, option, name, message):
    value = str(tmp_path / name) if option in ("--out", "--filmstrip") else name
    code, _, err = gaframe("replay", platformer_run, option, value)
    assert code == 2 and err.startswith("error: ") and message in err and err.count("\n") == 1
    assert list(tmp_path.iterdir()) == []


def test_a_missing_run_directory_is_one_line(gaframe, tmp_path):
    code, _, err = gaframe("replay", tmp_path / "nothing")
    assert code == 2 and err.startswith("error: ") and err.count("\n") == 1


def test_a_game_without_render_is_told_what_to_implement(echo_plugin, gaframe, tmp_path):
    run = tmp_path / "echo"
    assert gaframe("run", "--env", "echo", "--generations", "2", "--seed", "0", "--out", run, "-q").code == 0
    code, printed, err = gaframe("replay", run)
    assert code == 2 and printed == ""
    assert err.count("\n") == 1 and "has no render()" in err and "'echo'" in err and "(H, W, 3) uint8" in err
    assert not (run / "replay.gif").exists()


def test_an_mp4_holds_every_state_and_holds_the_last(platformer_run, gaframe, tmp_path):
    ffmpeg = pytest.importorskip("imageio_ffmpeg")
    target = tmp_path / "replay.mp4"
    code, _, err = gaframe("replay", platformer_run, "--out", target, "--fps", "20")
    assert code == 0, err
    reader = ffmpeg.read_frames(str(target))
    meta = next(reader)
    count = sum(1 for _ in reader)
    scenes = expected(platformer_run, keep=lambda steps: (0,))
    # every state once, the last of each scenario held a second (20 frames instead of 1)
    assert count == sum(e.steps + 1 for e, _ in scenes) + len(scenes) * 19
    h, w = scenes[0][1][0].shape[:2]
    assert meta["size"] == (w + w % 2, BAND + h + (BAND + h) % 2) and meta["fps"] == 20


def test_the_maze_filmstrip_has_one_panel_per_item(maze_run, gaframe, tmp_path):
    target = tmp_path / "items.png"
    code, printed, err = gaframe("replay", maze_run, "--filmstrip", target)
    assert code == 0, err
    assert printed.strip() == f"wrote {target}" and not (maze_run / "replay.gif").exists()  # the strip alone
    (episode, renders), = expected(maze_run)
    env = open_run(maze_run)._run.task.env
    moments = env.replay_moments(episode)
    assert len(moments) == len(env.map.items)
    sheet = np.asarray(PIL.open(target).convert("RGB"))
    h, w = renders[0].shape[:2]
    # two rows of two panels (each a caption band and the frame, 3 pixels of margin round it)
    assert sheet.shape[:2] == (2 * (BAND + h + 6), 2 * (w + 6))
    for j, (index, caption) in enumerate(moments):
        panel = sheet[(j // 2) * (BAND + h + 6) + 3 + BAND:][:h, (j % 2) * (w + 6) + 3:][:, :w]
        assert np.array_equal(panel, renders[index]), caption
        assert caption.startswith(f"item {j + 1} ")


def test_importing_the_cli_loads_no_image_library_or_game():
    code = ("import sys, gaframe.cli; heavy = [m for m in sys.modules if m.split('.')[0] in "
            "('PIL', 'matplotlib', 'imageio_ffmpeg', 'numba', 'gaframe_platformer', 'gaframe_maze', "
            "'gaframe_vehicle')]; print(heavy)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
