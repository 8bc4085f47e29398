"""Registers the map navigator and its components with gaframe."""

from gaframe import ActionCodecSpec, EnvironmentSpec, FitnessSpec, PerceptionSpec, hookimpl


@hookimpl
def gaframe_environments():
    yield EnvironmentSpec(
        name="maze",
        factory="gaframe_maze.env:MazeEnv",
        summary="collect the items of a 20 x 10 map in order, seeing only the next one's direction "
                "(options: map, map_seed, items, steps_per_item; map=A,B: several maps, with aggregate=mean|min)",
        perception="item-direction", codec="moves", fitness="items", series_length=4,
        deterministic=True, scenario_option="map",
    )


@hookimpl
def gaframe_perceptions():
    yield PerceptionSpec(name="item-direction", factory="gaframe_maze.components:ItemDirection",
                         summary="signed direction (dx, dy) of the current item, 2 bits each (n=4)",
                         environments=("maze",))
    yield PerceptionSpec(name="item-direction-walls", factory="gaframe_maze.components:ItemDirectionWalls",
                         summary="the item's direction and the 4 walls around the character, 1 bit each (n=8)",
                         environments=("maze",))


@hookimpl
def gaframe_action_codecs():
    yield ActionCodecSpec(name="moves", factory="gaframe_maze.components:Moves",
                          summary="up, right, down, left (k=2)",
                          environments=("maze",))


@hookimpl
def gaframe_fitness_functions():
    yield FitnessSpec(name="items", factory="gaframe_maze.components:ItemsWithCloseness",
                      summary="per item: 1.0 collected, else 0.5 x the share of the road distance closed",
                      environments=("maze",))
    yield FitnessSpec(name="collected", factory="gaframe_maze.components:ItemsCollected",
                      summary="the paper's: the fraction of the items collected",
                      environments=("maze",))
