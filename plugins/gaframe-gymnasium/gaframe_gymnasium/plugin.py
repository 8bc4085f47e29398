"""Registers the Gymnasium bridge with gaframe: the game ``gym`` and its components."""

from gaframe import ActionCodecSpec, EnvironmentSpec, FitnessSpec, PerceptionSpec, hookimpl


@hookimpl
def gaframe_environments():
    yield EnvironmentSpec(
        name="gym",
        factory="gaframe_gymnasium.bridge:GymEnv",
        summary="any registered Gymnasium environment (options: id, max_steps, vector=auto|on|off; every other "
                "option goes to gymnasium.make, e.g. --set id=FrozenLake-v1 --set is_slippery=false)",
        perception="gym-auto", codec="gym-actions", fitness="normalized-return",
        deterministic=False, options={"id": "CartPole-v1"},
    )


@hookimpl
def gaframe_perceptions():
    yield PerceptionSpec(name="gym-auto", factory="gaframe_gymnasium.spaces:GymAuto",
                         summary="from the observation space: Discrete index bits, MultiBinary bits, Box bins "
                                 "(options: bits, bins=width|quantile, bounds, samples, skip)",
                         environments=("gym",))
    yield PerceptionSpec(name="minigrid-cells", factory="gaframe_gymnasium.minigrid:MinigridCells",
                         summary="a MiniGrid agent's cells ahead, left and right: open, blocked, goal or lava, "
                                 "2 bits each (n=6; needs the minigrid package)",
                         environments=("gym",))


@hookimpl
def gaframe_action_codecs():
    yield ActionCodecSpec(name="gym-actions", factory="gaframe_gymnasium.spaces:GymActions",
                          summary="from the action space: Discrete(K) in ceil(log2 K) bits (a spare code plays "
                                  "code % K), MultiBinary(k) in k bits, MultiDiscrete a field per dimension, a "
                                  "bounded Box bins= values per dimension (option: bins, default 5)",
                          environments=("gym",))


@hookimpl
def gaframe_fitness_functions():
    yield FitnessSpec(name="normalized-return", factory="gaframe_gymnasium.fitness:NormalizedReturn",
                      summary="(return - low) / (high - low) clipped to [0, 1]; high: the spec's reward_threshold "
                              "(options: low, high)",
                      environments=("gym",))
    yield FitnessSpec(name="success", factory="gaframe_gymnasium.fitness:Success",
                      summary="1 if the episode terminated with a positive last reward (option: last_reward=any "
                              "counts every terminated episode)",
                      environments=("gym",))
    yield FitnessSpec(name="minigrid-progress", factory="gaframe_gymnasium.fitness:MinigridProgress",
                      summary="MiniGrid, shaped: 1 at the goal, else weight * the share of the way to it covered "
                              "(key and door included; 0 in lava; option: weight=0.5)",
                      environments=("gym",))
