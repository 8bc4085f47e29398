"""Registers the platformer and its components with gaframe."""

from gaframe import ActionCodecSpec, EnvironmentSpec, FitnessSpec, PerceptionSpec, hookimpl


@hookimpl
def gaframe_environments():
    yield EnvironmentSpec(
        name="platformer",
        factory="gaframe_platformer.env:PlatformerEnv",
        summary="reach the flag pole past enemies, holes and walls; a 3 x 3 grid sensor "
                "(options: level, difficulty, level_seed, max_ticks, actions=walk|run; level=A,B: several levels, with "
                "aggregate=mean|min)",
        perception="grid12", codec="controls", fitness="paper-progress", series_length=1,
        deterministic=True, scenario_option="level",
    )


@hookimpl
def gaframe_perceptions():
    yield PerceptionSpec(name="grid12", factory="gaframe_platformer.components:GridSensors",
                         summary="enemy-or-hole bits of 7 neighbour cells, wall bits of 5 (n=12)",
                         environments=("platformer",))
    yield PerceptionSpec(name="grid14", factory="gaframe_platformer.components:GridAhead",
                         summary="grid12, then an enemy-or-hole bit two columns right and an on-the-ground bit (n=14)",
                         environments=("platformer",))


@hookimpl
def gaframe_action_codecs():
    yield ActionCodecSpec(name="controls", factory="gaframe_platformer.components:Controls",
                          summary="left, right, jump, right + jump (k=2); with actions=run also run left/right (+ jump) (k=3)",
                          environments=("platformer",))


@hookimpl
def gaframe_fitness_functions():
    yield FitnessSpec(name="paper-progress", factory="gaframe_platformer.components:PaperProgress",
                      summary="the paper's: progress toward the flag, 1.0 at the flag, epsilon on death",
                      environments=("platformer",))
    yield FitnessSpec(name="kept-progress", factory="gaframe_platformer.components:KeptProgress",
                      summary="progress toward the flag, kept when the character dies",
                      environments=("platformer",))
