"""Broken components: each class makes one mistake, named in its docstring."""

from __future__ import annotations

import numpy as np

from gaframe import EngineSetup


# -- perceptions (played on nibble: observations are ints 0..15, n = 4) ----------------------
class OffByOne:
    """Mistake: reverses the code as 16 - observation (not 15 - ...): code 0 becomes 16 = 2**n."""

    n = 4

    def __call__(self, observation):
        return 16 - observation


class FloatCode:
    """Mistake: the code as a float (0.0 for code 0), not an int."""

    n = 4

    def __call__(self, observation):
        return float(observation)


class MinusOne:
    """Mistake: codes -1..14: code 0 becomes -1, outside [0, 16)."""

    n = 4

    def __call__(self, observation):
        return observation - 1


class IntObservation:
    """Declares no game but reads the observation as one int: a tuple (the vehicle's) raises TypeError."""

    n = 4

    def __call__(self, observation):
        return int(observation) % 16


class AnswersButThree:
    """Mistake: decode has no answer for code 3 (a KeyError), though k = 2 bits make codes 0..3."""

    k = 2
    names = ("zero", "one", "two", "three")

    def decode(self, code):
        return {0: 0, 1: 1, 2: 2}[int(code)]


# -- fitness functions ----------------------------------------------------------------------
class TwoColumns:
    """Mistake: score and share of steps side by side, shape (N, 2) instead of (N,)."""

    def __call__(self, episodes):
        score = episodes.reward / np.maximum(episodes.steps, 1)
        return np.column_stack([score, np.ones_like(score)])


class FinishBonus:
    """Mistake: 0.5 for playing plus 1.0 for finishing: a finished episode scores 1.5."""

    def __call__(self, episodes):
        return 0.5 + episodes.terminated.astype(np.float64)


class ZeroOverZero:
    """Mistake: right answers per wrong answer of a perfect player, 0 / 0 = NaN."""

    def __call__(self, episodes):
        right = np.zeros(len(episodes))
        return right / right


class ReadsMissingColumn:
    """Mistake: reads info["score"], a column the game never reports (its info has "t")."""

    def __call__(self, episodes):
        return np.asarray(episodes.info["score"], dtype=np.float64)


# -- selection schemes ----------------------------------------------------------------------
class PastTheEnd:
    """Mistake: counts from 1, so "the last genome" is index len(fitness), outside the population."""

    def __call__(self, fitness, count, rng):
        return np.full(count, len(fitness))


class BreaksInGeneration3:
    """A fair binary tournament for two calls; from the third call it returns len(fitness)."""

    def __init__(self):
        self.calls = 0

    def __call__(self, fitness, count, rng):
        self.calls += 1
        entrants = rng.integers(0, len(fitness), size=(count, 2))
        picks = entrants[np.arange(count), np.argmax(np.asarray(fitness)[entrants], axis=1)]
        return picks if self.calls <= 2 else np.full(count, len(fitness))


def _ranks(size):
    return np.arange(size)


class BugInInit:
    """Mistake: its own __init__ calls a helper with an argument it does not take (TypeError)."""

    def __init__(self, size: int = 3):
        self.ranks = _ranks(size, reverse=True)

    def __call__(self, fitness, count, rng):
        return rng.integers(0, len(fitness), size=count)


# -- variation operators --------------------------------------------------------------------
class IntMask:
    """Mistake: a uniform swap mask of 0/1 ints (int64), not bools."""

    def __call__(self, a, b, rng):
        return rng.integers(0, 2, size=a.shape)


class FloatBits:
    """Mistake: flips bits right but returns float64 0.0/1.0."""

    def __call__(self, genomes, rate, rng, layout):
        flips = (rng.random(genomes.shape) < rate).astype(np.uint8)
        return (genomes ^ flips).astype(np.float64)


class InPlace:
    """Mistake: flips the bits of its input and returns the input itself."""

    def __call__(self, genomes, rate, rng, layout):
        genomes ^= (rng.random(genomes.shape) < rate).astype(np.uint8)
        return genomes


# -- engines --------------------------------------------------------------------------------
class FloatGenomes:
    """Mistake: a random-search engine whose ask() returns the population as float64."""

    def __init__(self, setup: EngineSetup):
        self.layout, self.size, self.rng = setup.layout, setup.population, setup.rng
        self.population = setup.layout.random(setup.population, setup.rng)
        self.generation = 0

    def ask(self):
        return self.population.astype(np.float64)

    def tell(self, fitness):
        self.population = self.layout.random(self.size, self.rng)
        self.generation += 1

    def state(self):
        return {"population": self.population, "generation": self.generation,
                "rng": self.rng.bit_generator.state}

    def restore(self, state):
        self.population = np.asarray(state["population"], dtype=np.uint8)
        self.generation = int(state["generation"])
        self.rng.bit_generator.state = state["rng"]


class ClaimsFresh(FloatGenomes):
    """Mistake: declares ``fresh_arrays`` (the kernel may keep its arrays without copying), but
    breeds each new population in the array it handed out last."""

    fresh_arrays = True

    def ask(self):
        return self.population

    def tell(self, fitness):
        self.population[:] = self.layout.random(self.size, self.rng)
        self.generation += 1


# -- evaluators -----------------------------------------------------------------------------
class DropsTheLast:
    """Mistake: evaluates serially but loses the last genome's fitness: one value too few."""

    def __init__(self, problem):
        self.task = problem.build()

    def evaluate(self, genomes, seed):
        return self.task.evaluate(genomes, seed)[:-1]

    def close(self):
        pass
