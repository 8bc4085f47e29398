"""What the bridge knows about particular Gymnasium environments, by family.

A family is the id without its version and namespace (``CartPole-v1`` -> ``CartPole``).
Nothing here is required: an environment the bridge does not know gets ``x0 in [a, b)``
for its dimensions, ``action 2`` for its actions, and must be given the bounds of its
return by the user (``--set fitness.low=... --set fitness.high=...``).
"""

from __future__ import annotations

from typing import Any

#: Names of a Box observation's dimensions, in order.
DIMENSIONS: dict[str, tuple[str, ...]] = {
    "CartPole": ("cart position", "cart velocity", "pole angle", "pole angular velocity"),
    "MountainCar": ("position", "velocity"),
    "MountainCarContinuous": ("position", "velocity"),
    "Acrobot": ("cos θ1", "sin θ1", "cos θ2", "sin θ2", "θ1 velocity", "θ2 velocity"),
    "Pendulum": ("cos θ", "sin θ", "angular velocity"),
    "LunarLander": ("x", "y", "x velocity", "y velocity", "angle", "angular velocity", "left leg contact",
                    "right leg contact"),
}

#: Names of the fields of a Tuple observation, in order.
FIELDS: dict[str, tuple[str, ...]] = {
    "Blackjack": ("player sum", "dealer card", "usable ace"),
}

#: Names of a Discrete action space's actions, in order.
ACTIONS: dict[str, tuple[str, ...]] = {
    "CartPole": ("push left", "push right"),
    "MountainCar": ("accelerate left", "don't accelerate", "accelerate right"),
    "Acrobot": ("torque -1", "torque 0", "torque +1"),
    "FrozenLake": ("left", "down", "right", "up"),
    "FrozenLake8x8": ("left", "down", "right", "up"),
    "CliffWalking": ("up", "right", "down", "left"),
    "CliffWalkingSlippery": ("up", "right", "down", "left"),
    "Taxi": ("south", "north", "east", "west", "pickup", "dropoff"),
    "Blackjack": ("stick", "hit"),
    "LunarLander": ("do nothing", "fire left engine", "fire main engine", "fire right engine"),
}
#: Every MiniGrid environment's actions.
MINIGRID_ACTIONS = ("turn left", "turn right", "forward", "pick up", "drop", "toggle", "done")

#: The return of the worst and of a solving episode, for ``normalized-return``, where the
#: spec's reward_threshold is missing or the worst return is not 0. ``None``: the spec's
#: threshold; ``"-cap"``: -1 a step for the whole episode, minus the bridge's step cap;
#: ``"-10cap"``: -10 a step (Taxi's illegal pickup or dropoff at every step).
RETURNS: dict[str, tuple[float | str, float | None]] = {
    "CartPole": (0.0, None),                 # +1 a step; threshold 475 of 500
    "MountainCar": ("-cap", None),           # -1 a step (200 steps); threshold -110
    "Acrobot": ("-cap", None),               # -1 a step (500 steps); threshold -100
    "FrozenLake": (0.0, 1.0),                # 1 at the goal (the spec's 0.7 is a success rate)
    "FrozenLake8x8": (0.0, 1.0),
    "CliffWalking": ("-cap", -13.0),         # -1 a step (the bridge's cap, 200), -13 the shortest path
    "CliffWalkingSlippery": ("-cap", -13.0),
    # -1 a step, -10 a wrong pickup or dropoff: at worst -10 a step (200 steps). The spec's threshold 8 is above
    # what any table can reach as a mean over the 300 starts (the optimum's exact mean is 7.93, value
    # iteration: benchmarks/sparse.py); 7.0 is the sparse suite's target (docs/sparse.md)
    "Taxi": ("-10cap", 7.0),
    "Blackjack": (-1.0, 1.0),
    "Pendulum": (-3300.0, -200.0),           # at worst -16.27 a step (200 steps); -200 the usual threshold
}

#: Families whose episodes do not depend on the seed when ``is_slippery`` is false (a fixed
#: start, deterministic moves). Checked by the tests with ``gaframe.testing.check_plugin``.
DETERMINISTIC_UNLESS_SLIPPERY = ("FrozenLake", "FrozenLake8x8", "CliffWalking", "CliffWalkingSlippery")

#: MiniGrid environments with a fixed start and goal: deterministic.
DETERMINISTIC_IDS = ("MiniGrid-Empty-5x5-v0", "MiniGrid-Empty-6x6-v0", "MiniGrid-Empty-8x8-v0",
                     "MiniGrid-Empty-16x16-v0")


TILES = {"S": "start", "F": "frozen", "H": "hole", "G": "goal"}


def family(env_id: str) -> str:
    """``CartPole-v1`` -> ``CartPole``; ``ale_py/Pong-v5`` -> ``Pong``."""
    name = env_id.rpartition("/")[2]
    base, sep, version = name.rpartition("-v")
    return base if sep and version.isdigit() else name


def discrete_state_words(family_name: str, unwrapped: Any, index: int) -> str | None:
    """Words for a Discrete observation of a known grid world, or None."""
    try:
        if family_name in ("FrozenLake", "FrozenLake8x8"):
            ncol = int(unwrapped.ncol)
            row, col = divmod(index, ncol)
            tile = unwrapped.desc[row, col].decode()
            return f"row {row}, col {col}, {TILES[tile]}"
        if family_name in ("CliffWalking", "CliffWalkingSlippery"):
            row, col = divmod(index, int(unwrapped.shape[1]))
            return f"row {row}, col {col}"
        if family_name == "Taxi":
            taxi_row, taxi_col, passenger, destination = unwrapped.decode(index)
            spots = "RGYB"
            where = "in the taxi" if passenger == 4 else f"at {spots[passenger]}"
            return f"taxi at row {taxi_row}, col {taxi_col}, passenger {where}, destination {spots[destination]}"
    except (AttributeError, IndexError, KeyError, TypeError, ValueError):
        return None
    return None
