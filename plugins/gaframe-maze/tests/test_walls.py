"""item-direction-walls: the item's direction and the four walls around, on the batch path as on the reference."""

import numpy as np
import pytest

from gaframe import Episodes, Problem, rollout
from gaframe.testing import check_same_episodes
from gaframe_maze.components import ItemDirection, ItemDirectionWalls, Moves
from gaframe_maze.env import MazeEnv
from gaframe_maze.maze_map import BUILTIN


@pytest.mark.parametrize("m", [1, 4])
@pytest.mark.parametrize("name", [*BUILTIN, "generated", "generated:7"])
def test_the_batch_path_plays_the_walls_as_the_reference_does(name, m):
    env = MazeEnv(map=name)
    perception = ItemDirectionWalls(env)
    assert env.supports_batch(perception, Moves())
    tables = np.random.default_rng(m).integers(0, 4, size=(40, 1 << perception.n, m))
    reference = Episodes.stack([rollout(env, perception, t, Moves(), seed=0) for t in tables])
    check_same_episodes(env.rollout_batch(tables, seed=0), reference)


def test_the_code_is_the_direction_then_up_right_down_left():
    env = MazeEnv(map="default")
    walls = ItemDirectionWalls(env)
    road = env.map.road
    r, c = env.map.start
    tr, tc = env.map.items[0]
    code = walls((r, c, int(tr), int(tc)))
    assert code >> 4 == ItemDirection()((r, c, int(tr), int(tc)))
    h, w = road.shape
    blocked = [not (0 <= r + dr < h and 0 <= c + dc < w and road[r + dr, c + dc])
               for dr, dc in ((-1, 0), (0, 1), (1, 0), (0, -1))]
    assert [(code >> b) & 1 for b in (3, 2, 1, 0)] == blocked
    assert walls.describe(0b0100_1010) == "item right (dx=+1, dy=+0); walls up, down"


def test_a_run_with_the_walls_plays_the_batch_path_with_256_entries():
    from gaframe.runtime.config import RunConfig
    from gaframe.runtime.run import Run

    run = Run(RunConfig(env="maze", perception="item-direction-walls", series_length=2, generations=2,
                        evaluator="serial", seed=0), write=False)
    assert run.task.path == "batch" and run.layout.entries == 256
    assert run.execute().evaluations > 0
    assert Problem.of(run.config).build().fast


@pytest.mark.filterwarnings("ignore:.*playing one episode at a time")
def test_on_several_maps_each_episode_reads_the_walls_of_its_own_map():
    """The kernel builds the perception with the first map's game; the reference path (replays,
    held-out scores) must still read the walls of the map each episode is on, as the batch path does."""
    options = {"env": {"map": "rooms,spiral,generated:3"}}
    make = lambda path: Problem(env="maze", perception="item-direction-walls", codec="moves",  # noqa: E731
                                fitness="items", series_length=3, options=options, rollout=path).build()
    batch, reference = make("batch"), make("reference")
    genomes = batch.layout.random(12, np.random.default_rng(4))
    assert np.array_equal(batch.evaluate(genomes, 0), reference.evaluate(genomes, 0))
    for genome, fitness in zip(genomes[:4], batch.evaluate(genomes[:4], 0)):
        assert np.mean(batch.scenario_fitness(batch.play(genome, 0))) == pytest.approx(fitness, abs=1e-12)
