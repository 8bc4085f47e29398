"""Registers the vehicle game and its components with gaframe."""

from gaframe import ActionCodecSpec, EnvironmentSpec, FitnessSpec, PerceptionSpec, hookimpl


@hookimpl
def gaframe_environments():
    yield EnvironmentSpec(
        name="vehicle",
        factory="gaframe_vehicle.env:VehicleEnv",
        summary="drive laps without touching a wall; five range sensors, pymunk (options: course, laps, "
                "sensor_range, start_jitter, heading_jitter; course=A,B: several courses, with aggregate=mean|min)",
        perception="range5", codec="steering", fitness="progress", series_length=1,
        deterministic=True, scenario_option="course",
        # pillars: about 1 in 10,000 random tables drives its laps (the oval: 28%), so the GA has work
        # to do (benchmarks/random_tables.py); a run's config.toml records its course. Runs recorded
        # before this default, which name no course, drove the oval (the default then).
        options={"course": "pillars"}, former_options={"course": "oval"},
    )


@hookimpl
def gaframe_perceptions():
    yield PerceptionSpec(name="range5", factory="gaframe_vehicle.components:RangeSensors",
                         summary="five binary range sensors at +60, +30, 0, -30, -60 degrees (n=5)",
                         environments=("vehicle",))
    yield PerceptionSpec(name="range5x2", factory="gaframe_vehicle.components:TwoRangeSensors",
                         summary="the five sensors at two ranges each, half the sensor range and all of it (n=10)",
                         environments=("vehicle",))


@hookimpl
def gaframe_action_codecs():
    yield ActionCodecSpec(name="steering", factory="gaframe_vehicle.components:Steering",
                          summary="straight, turn left 30, turn right 30, straight (k=2)",
                          environments=("vehicle",))


@hookimpl
def gaframe_fitness_functions():
    yield FitnessSpec(name="progress", factory="gaframe_vehicle.components:ShapedProgress",
                      summary="fraction of the laps' gates passed before the end; 1.0 for the laps",
                      environments=("vehicle",))
    yield FitnessSpec(name="paper", factory="gaframe_vehicle.components:PaperFitness",
                      summary="the paper's: 1.0 after the laps, epsilon otherwise (option: epsilon)",
                      environments=("vehicle",))
