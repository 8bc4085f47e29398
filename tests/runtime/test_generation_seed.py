"""generation_seed computes numpy's SeedSequence in blocks of generations: the same seeds, bit for bit
(a run's episodes, its resume and every earlier run directory depend on them)."""

import numpy as np
import pytest

from gaframe.runtime.seeds import generation_seed


def reference(seed, generation):
    return int(np.random.SeedSequence([seed, 1, generation]).generate_state(1, np.uint32)[0])


@pytest.mark.parametrize("seed", [0, 1, 3, 99, 2**31, 2**32 - 1, 2**32, 2**32 + 5, 2**64 - 1, 2**64,
                                  2**100 + 12345, 123456789012345])
def test_generation_seeds_are_numpys_seed_sequence(seed):
    generations = [0, 1, 2, 255, 256, 257, 1000, 4095, 65535, 2**31, 2**32 - 1, 2**32, 2**40]
    generations += np.random.default_rng(seed % 2**32).integers(0, 10**6, 40).tolist()
    for generation in generations:
        assert generation_seed(seed, generation) == reference(seed, generation), (seed, generation)
