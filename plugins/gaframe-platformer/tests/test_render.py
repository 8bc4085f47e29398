"""render(): the platformer's visible screen as an RGB frame, drawn with numpy."""

import time

import numpy as np

from gaframe_platformer import frame
from gaframe_platformer import physics as P
from gaframe_platformer.env import PlatformerEnv


def has(image, colour):
    return bool((image == np.array(colour, np.uint8)).all(axis=-1).any())


def test_a_frame_is_one_screen_with_the_character_blocks_and_sky():
    env = PlatformerEnv()
    env.reset()
    image = env.render()
    rows = env.level.shape[0]
    assert image.shape == (rows * P.TILE * frame.SCALE, P.VIEW * frame.SCALE, 3) and image.dtype == np.uint8
    assert has(image, frame.CHARACTER) and has(image, frame.BLOCK) and has(image, frame.SKY)


def test_the_screen_scrolls_with_the_character_and_shows_enemies_and_holes():
    env = PlatformerEnv(level="gaps")
    env.reset()
    seen_hole = False
    first = env.render()
    scrolled = False
    for t in range(400):
        _, _, terminated, truncated, _ = env.step(3 if t % 20 == 0 else 1)  # right, jumping now and then
        image = env.render()
        seen_hole |= has(image, frame.HOLE)
        scrolled |= env.x > P.VIEW and not np.array_equal(image[:, :40], first[:, :40])
        if terminated or truncated:
            break
    assert seen_hole and scrolled
    env.reset()
    assert len(env.level.enemies) and not has(env.render(), frame.ENEMY)  # the first enemy is screens away
    env.x = int(env.enemy_x0[0]) - P.VIEW // 4  # put the character where the first enemy is in view
    env._activate()
    assert has(env.render(), frame.ENEMY)


def test_frames_are_fast():
    env = PlatformerEnv()
    env.reset()
    start = time.perf_counter()
    for _ in range(100):
        env.render()
    assert (time.perf_counter() - start) / 100 < 0.01
