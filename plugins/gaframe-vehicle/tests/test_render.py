"""render(): the vehicle's current state as an RGB frame, drawn with numpy."""

import time

import numpy as np

from gaframe_vehicle import frame
from gaframe_vehicle.env import VehicleEnv


def has(image, colour):
    return bool((image == np.array(colour, np.uint8)).all(axis=-1).any())


def test_a_frame_shows_the_course_the_vehicle_and_lit_rays_only_where_a_sensor_sees_a_wall():
    env = VehicleEnv(course="pillars")
    obs, _ = env.reset()
    image = env.render()
    assert image.dtype == np.uint8 and image.ndim == 3 and image.shape[2] == 3
    assert has(image, frame.WALL) and has(image, frame.BODY)
    assert has(image, frame.RAY_LIT) == any(obs)
    while not any(obs):                   # drive straight on until a sensor sees a wall
        obs, *_ = env.step(0)
    lit = env.render()
    assert has(lit, frame.RAY_LIT)
    assert not np.array_equal(lit, image)  # the vehicle moved


def test_a_crash_is_drawn_red_and_frames_are_fast():
    env = VehicleEnv(course="oval")
    env.reset()
    info = {"crashed": False}
    for _ in range(200):
        _, _, done, _, info = env.step(0 if env.t % 3 else 1)  # veer left: into the inner wall
        if done:
            break
    assert info["crashed"] and has(env.render(), frame.CRASHED)
    start = time.perf_counter()
    for _ in range(50):
        env.render()
    assert (time.perf_counter() - start) / 50 < 0.02


def test_the_path_since_the_reset_is_drawn_when_every_step_is_rendered():
    env = VehicleEnv(course="oval")
    env.reset()
    assert not has(env.render(), frame.PATH)
    for _ in range(20):
        env.step(0)
        image = env.render()
    assert has(image, frame.PATH)
    env.reset()
    for _ in range(20):
        env.step(0)
    assert not has(env.render(), frame.PATH)  # rendered out of turn: no path invented
