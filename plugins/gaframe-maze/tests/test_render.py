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


def walk_to_next_item(env):
    """Down the road distance to the current item, rendering after every step."""
    k = env.k
    while env.k == k:
        r, c = env.r, env.c
        moves = [(a, env.map.dist[k][r + dr, c + dc]) for a, (dr, dc) in enumerate([(-1, 0), (0, 1), (1, 0), (0, -1)])
                 if env.map.road[r + dr, c + dc]]
        env.step(min(moves, key=lambda m: m[1])[0])
        env.render()


def test_each_items_walk_is_a_trail_in_its_colour():
    env = MazeEnv()
    env.reset()
    env.render()
    start = tuple(env.map.start)
    walk_to_next_item(env)
    image = env.render()
    path = env._trails.paths[0]
    assert path[0] == start and path[-1] == tuple(env.map.items[0])
    assert len(path) == env.t + 1
    middle = path[len(path) // 2]
    assert colour_at(image, *middle) == frame.trail_colour(0)  # the walk to item 1, drawn at the switch
    walk_to_next_item(env)
    image = env.render()
    assert colour_at(image, *env._trails.paths[1][1]) == frame.trail_colour(1)
    # item 1, reached: a small square of its colour
    assert colour_at(image, *env.map.items[0]) == frame.trail_colour(0)


def test_moments_are_the_steps_that_end_each_item():
    from types import SimpleNamespace

    trace = [{"item": 0, "collected": 0}] + [{"item": 0, "collected": 0}] * 4 + [{"item": 1, "collected": 1}] + \
        [{"item": 1, "collected": 1}] * 2 + [{"item": 2, "collected": 1}]
    assert frame.moments(SimpleNamespace(trace=trace)) == [(5, "item 1 collected in 5 moves"),
                                                           (8, "item 2 missed in 3 moves")]
