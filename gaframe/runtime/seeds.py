"""Every random stream of a run, from its one master seed through ``numpy.random.SeedSequence``.

- ``[seed, 0]``: the engine's generator in the first round, ``[seed, 3, round]`` in a later one;
- ``[seed, 1, generation]``: a generation's seed (common random numbers: every genome meets it),
  from which each episode derives its own (``[generation seed, scenario, episode]``);
- ``[seed, 2, index]``: the held-out seeds the elitist is validated on, never drawn in training.
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np


def episode_seed(seed: int, scenario: int, episode: int) -> int:
    """The seed of one episode of an evaluation: distinct for every scenario and episode."""
    return int(np.random.SeedSequence([seed, scenario, episode]).generate_state(1, np.uint32)[0])


def generation_seed(seed: int, generation: int) -> int:
    """The seed a generation's evaluations derive their episode seeds from (common random numbers):
    ``SeedSequence([seed, 1, generation]).generate_state(1)[0]``, worked out for 256 generations at a
    time (a SeedSequence costs tens of microseconds, a generation's bookkeeping should not)."""
    if 0 <= generation < 2**32 and seed >= 0:
        return _generation_seeds(seed, generation >> 8)[generation & 255]
    return int(np.random.SeedSequence([seed, 1, generation]).generate_state(1, np.uint32)[0])


@functools.lru_cache(maxsize=64)
def _generation_seeds(seed: int, block: int) -> tuple[int, ...]:
    return tuple(seed_sequence_states([*_uint32_words(seed), 1], np.arange(block << 8, (block + 1) << 8)).tolist())


def _uint32_words(value: int) -> list[int]:
    """A non-negative int as SeedSequence takes it: its 32-bit words, lowest first (0: one word)."""
    words = [value & 0xFFFFFFFF]
    value >>= 32
    while value:
        words.append(value & 0xFFFFFFFF)
        value >>= 32
    return words


def seed_sequence_states(words: list[int], last: np.ndarray) -> np.ndarray:
    """``SeedSequence(entropy).generate_state(1, np.uint32)[0]`` for each entry of ``last`` (values below
    2**32), the entropy being ``words`` (32-bit words) followed by that entry: numpy's algorithm
    (``numpy.random.bit_generator``, pool size 4) on whole arrays."""
    mask = np.uint64(0xFFFFFFFF)
    constant = [0x43B0D7E5]  # INIT_A, multiplied by MULT_A at each hashmix

    def hashmix(value: Any) -> Any:
        value = np.bitwise_xor(value, np.uint64(constant[0]))
        constant[0] = constant[0] * 0x931E8875 & 0xFFFFFFFF
        value = value * np.uint64(constant[0]) & mask
        return value ^ (value >> np.uint64(16))

    def mix(x: Any, y: Any) -> Any:
        result = (np.uint64(0xCA01F9DD) * x - np.uint64(0x4973F715) * y) & mask
        return result ^ (result >> np.uint64(16))

    # arrays throughout (one entry for a fixed word): numpy wraps array arithmetic silently, scalars warn
    entropy = [np.full(1, w, np.uint64) for w in words] + [np.asarray(last, dtype=np.uint64)]
    pool = [hashmix(entropy[i] if i < len(entropy) else np.zeros(1, np.uint64)) for i in range(4)]
    for src in range(4):
        for dst in range(4):
            if src != dst:
                pool[dst] = mix(pool[dst], hashmix(pool[src]))
    for src in range(4, len(entropy)):
        for dst in range(4):
            pool[dst] = mix(pool[dst], hashmix(entropy[src]))
    constant_b = 0x8B51F9DD * 0x58F38DED & 0xFFFFFFFF  # INIT_B times MULT_B
    value = (pool[0] ^ np.uint64(0x8B51F9DD)) * np.uint64(constant_b) & mask
    value = value ^ (value >> np.uint64(16))
    return np.broadcast_to(value, np.shape(last)).astype(np.uint32)


def validation_seed(seed: int, index: int) -> int:
    """Held-out seeds for re-scoring the elitist: a stream training never draws from."""
    return int(np.random.SeedSequence([seed, 2, index]).generate_state(1, np.uint32)[0])


def engine_rng(seed: int, round: int = 1) -> np.random.Generator:
    """The engine's generator: ``[seed, 0]`` in the first round, ``[seed, 3, round]`` in a later one."""
    entropy = [seed, 0] if round == 1 else [seed, 3, round]
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence(entropy)))
