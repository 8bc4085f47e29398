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


def test_the_trail_follows_the_character_and_a_lone_state_has_none():
    env = PlatformerEnv()
    env.reset()
    env.render()
    for _ in range(30):
        env.step(1)
        image = env.render()
    assert has(image, frame.TRAIL_DOT) and len(env._trail) == frame.TRAIL + 1
    env.reset()
    for _ in range(5):
        env.step(1)
    assert not has(env.render(), frame.TRAIL_DOT)  # rendered out of turn: no trail invented


def test_moments_are_around_a_move_back_and_the_jump_after_it():
    """A hand-made episode: right, back four ticks, then right + jump: the panels follow it."""
    from gaframe import rollout
    from gaframe_platformer.components import Controls, GridSensors

    class Script:
        def __init__(self, env, actions):
            self.env, self.actions, self.t = env, actions, 0

        def reset(self, **kw):
            self.t = 0
            return self.env.reset(**kw)

        def step(self, _):
            action = self.actions[min(self.t, len(self.actions) - 1)]
            self.t += 1
            return self.env.step(action)

    env = PlatformerEnv(max_ticks=80)
    actions = [1] * 20 + [0] * 4 + [3] + [1] * 60
    episode = rollout(Script(env, actions), GridSensors(), np.zeros((4096, 1), np.int64), Controls(), record=True)
    moments = dict((text, i) for i, text in env.replay_moments(episode))
    assert moments["decides to move back"] == 20 and moments["turns forward"] == 24
    assert moments["jumps"] == 25 and moments["12 ticks before"] == 8
    xs = [t["x"] for t in episode.trace]
    ys = [t["y"] for t in episode.trace]
    assert xs[21] < xs[20] and ys[25] < ys[24]
    top, land = moments["top of the jump"], moments["lands"]
    assert ys[top] == min(ys) and ys[land] == ys[0] and top < land
    still = PlatformerEnv().replay_moments(rollout(Script(PlatformerEnv(max_ticks=30), [1]), GridSensors(),
                                                   np.zeros((4096, 1), np.int64), Controls(), record=True))
    assert still[0] == (0, "no move back in this episode") and len(still) == 6
