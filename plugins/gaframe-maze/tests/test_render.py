"""render(): the maze's current state as an RGB frame, drawn with numpy."""

import time

import numpy as np

from gaframe_maze import frame
from gaframe_maze.env import MazeEnv


def colour_at(image, r, c):
    return tuple(image[r * frame.CELL + frame.CELL // 2, c * frame.CELL + frame.CELL // 2])


def test_a_frame_shows_the_map_the_character_and_the_current_item():
    env = MazeEnv()
    env.reset()
    image = env.render()
    h, w = env.map.shape
    assert image.shape == (h * frame.CELL, w * frame.CELL, 3) and image.dtype == np.uint8
    assert colour_at(image, *env.map.start) == frame.CHARACTER
    assert colour_at(image, *env.map.items[0]) == frame.ITEM
    wall = np.argwhere(~env.map.road)[0]
    assert colour_at(image, *wall) == frame.WALL
    for action in (1, 2, 3, 0):
        env.step(action)
        image = env.render()
        assert colour_at(image, env.r, env.c) == frame.CHARACTER


def test_the_target_moves_on_when_an_item_is_collected_and_frames_are_fast():
    env = MazeEnv()
    env.reset()
    first = tuple(env.map.items[0])
    while env.k == 0:  # walk the road distance downhill to the first item
        r, c = env.r, env.c
        moves = [(a, env.map.dist[0][r + dr, c + dc]) for a, (dr, dc) in enumerate([(-1, 0), (0, 1), (1, 0), (0, -1)])
                 if env.map.road[r + dr, c + dc]]
        env.step(min(moves, key=lambda m: m[1])[0])
    image = env.render()
    assert colour_at(image, *first) == frame.CHARACTER
    assert colour_at(image, *env.map.items[1]) == frame.ITEM
    start = time.perf_counter()
    for _ in range(100):
        env.render()
    assert (time.perf_counter() - start) / 100 < 0.01
