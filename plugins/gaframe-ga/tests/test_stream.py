"""The GA's random stream, pinned: the same seed gives the same populations as gaframe-ga 0.2.0.

A speed-up of the engine or its operators must not change what a seed breeds (runs are
reproducible across versions, and a checkpoint resumed by a newer gaframe-ga goes on as the
old one would have). Each case runs 12 generations on fitness with ties (the share of 1 bits,
rounded) and digests every population and the generator's final state; the digests were
taken from the code before any of the speed work of issue 11.
"""

import hashlib
import json

import numpy as np
import pytest

from gaframe import EngineSetup, TableLayout
from gaframe_ga.engine import GenerationalGA
from gaframe_ga.operators import BitFlip, EntryMutation, OnePoint, TwoPoint, Uniform
from gaframe_selection.schemes import Rank, Roulette, Tournament, Truncation

CASES = {
    # name: (n, k, m), population, selection, crossover, mutation, crossover rate, mutation rate, elitism
    "8192-default": ((13, 1, 1), 100, Tournament(3), OnePoint(), BitFlip(), 0.9, 0.05, 1),
    "128-odd-e0": ((6, 2, 1), 7, Tournament(2), OnePoint(), BitFlip(), 0.7, 0.01, 0),
    "128-e2-two": ((6, 2, 1), 10, Roulette(), TwoPoint(), BitFlip(), 0.9, 0.3, 2),
    "300-uni-entry": ((5, 3, 2), 21, Rank(), Uniform(0.3), EntryMutation(), 1.0, 0.1, 3),
    "4096-trunc": ((12, 1, 1), 50, Truncation(0.4), OnePoint(), BitFlip(), 0.5, 0.002, 1),
    "1-bit": ((0, 1, 1), 5, Tournament(3), OnePoint(), BitFlip(), 0.9, 0.5, 1),
}

PINNED = {
    "8192-default/0": "15fcf2e45096ae02",
    "8192-default/1": "780d3bade74b8009",
    "8192-default/7": "92af01bf7f468959",
    "128-odd-e0/0": "b102438f23b83ec9",
    "128-odd-e0/1": "3c6eb7fcd3f9ae7e",
    "128-odd-e0/7": "be3ed5e3f7451c15",
    "128-e2-two/0": "23beafb2eca690d6",
    "128-e2-two/1": "de2ea3422c6b7eba",
    "128-e2-two/7": "2f70bbee589e8b24",
    "300-uni-entry/0": "556728669012a567",
    "300-uni-entry/1": "8094153d2fdb7964",
    "300-uni-entry/7": "cb9398e56d2216c9",
    "4096-trunc/0": "e279165d9414ff98",
    "4096-trunc/1": "62c009acf3f347ae",
    "4096-trunc/7": "f513e0fa6cadccd0",
    "1-bit/0": "6d052a4b99880b2a",
    "1-bit/1": "139f836050ac6ea2",
    "1-bit/7": "e75e75e7561c3c58",
}


def digest(case, seed, generations=12):
    (n, k, m), population, selection, crossover, mutation, cx, mut, elitism = CASES[case]
    engine = GenerationalGA(EngineSetup(layout=TableLayout(n, k, m), population=population, selection=selection,
                                        crossover=crossover, mutation=mutation, crossover_rate=cx,
                                        mutation_rate=mut, elitism=elitism, rng=np.random.default_rng(seed)))
    h = hashlib.sha256()
    for _ in range(generations):
        pop = engine.ask()
        h.update(pop.tobytes())
        engine.tell(np.round(pop.mean(axis=1), 2))
    h.update(engine.ask().tobytes())
    h.update(json.dumps(engine.rng.bit_generator.state, sort_keys=True, default=int).encode())
    return h.hexdigest()[:16]


@pytest.mark.parametrize("key", sorted(PINNED))
def test_a_seed_breeds_the_populations_it_always_bred(key):
    case, seed = key.split("/")
    assert digest(case, int(seed)) == PINNED[key]
