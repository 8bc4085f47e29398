"""A third-party plugin frozen as gaframe 0.1 documented it: only ``gaframe``'s public API.

A copy of tests/plugins/gaframe-echo as it was written against the 0.1 hooks, renamed
(``classic-`` names) so the two install side by side: one ``gaframe_variation_operators``
hook with ``OperatorSpec``, an engine factory taking ``layout=, population=, ...``, specs
without ``environments=``; plus a ``rollout_batch`` without ``supports_batch`` and
observers that read ``run.config``, ``run.directory.path``, ``run.layout`` and ``run.task``,
as 0.1 plugins did. Gaframe 0.2 must still run it, saying each deprecation once.
"""
import numpy as np

import gaframe
from gaframe import (ActionCodecSpec, EngineSpec, EnvironmentSpec, Episodes, FitnessSpec, OperatorSpec,
                     PerceptionSpec, SelectionSpec)


@gaframe.hookimpl
def gaframe_environments():
    yield EnvironmentSpec(
        name="classic-echo", factory="gaframe_classic.plugin:EchoEnv",
        summary="answer each 3-bit code with its value mod 4",
        perception="classic-echo-code", codec="classic-echo-actions", fitness="classic-echo-score",
        deterministic=False, options={"length": 16},
    )


@gaframe.hookimpl
def gaframe_perceptions():
    yield PerceptionSpec(name="classic-echo-code", factory="gaframe_classic.plugin:EchoPerception")


@gaframe.hookimpl
def gaframe_action_codecs():
    yield ActionCodecSpec(name="classic-echo-actions", factory="gaframe_classic.plugin:EchoCodec")


@gaframe.hookimpl
def gaframe_fitness_functions():
    yield FitnessSpec(name="classic-echo-score", factory="gaframe_classic.plugin:EchoScore")


@gaframe.hookimpl
def gaframe_selection_schemes():
    yield SelectionSpec(name="classic-boltzmann", factory="gaframe_classic.plugin:Boltzmann",
                        summary="softmax of fitness / temperature")


@gaframe.hookimpl
def gaframe_engines():
    yield EngineSpec(name="classic-random-search", factory="gaframe_classic.plugin:RandomSearch",
                     summary="a fresh random population each generation; the elitism best survive")


@gaframe.hookimpl
def gaframe_variation_operators():
    yield OperatorSpec(name="classic-hux", operator="crossover", factory="gaframe_classic.plugin:HalfUniform",
                       summary="swap exactly half of the bits in which the parents differ (CHC)")


@gaframe.hookimpl
def gaframe_run_started(run):
    """A 0.1 observer: it notes what the run plays in the run directory."""
    if run.config.env != "classic-echo":
        return
    path = run.directory.path
    task = run.task
    lines = [f"started {run.config.env} in {path}",
             f"layout n={run.layout.n} k={run.layout.k} m={run.layout.m} entries={run.layout.entries}",
             f"task {type(task.env).__name__} {type(task.perception).__name__} {type(task.codec).__name__}"]
    (path / "classic-observer.txt").write_text("\n".join(lines) + "\n")


@gaframe.hookimpl
def gaframe_generation_done(run, stats):
    """A 0.1 observer: one line per generation, appended to the same file."""
    if run.config.env != "classic-echo":
        return None
    with open(run.directory.path / "classic-observer.txt", "a") as out:
        out.write(f"generation {stats.generation} best {stats.best!r} evaluations {stats.evaluations}\n")
    return None


class EchoEnv:
    """Shows a random 3-bit code each step; the right answer is code % 4."""

    def __init__(self, length: int = 16):
        self.length = length

    def reset(self, *, seed=None, options=None):
        self.rng = np.random.default_rng(seed)
        self.t = 0
        self.code = int(self.rng.integers(0, 8))
        return self.code, {"t": 0}

    def step(self, action):
        reward = float(action == self.code % 4)
        self.t += 1
        self.code = int(self.rng.integers(0, 8))
        return self.code, reward, self.t >= self.length, False, {"t": self.t}

    def rollout_batch(self, tables, *, seed, scenario):
        """0.1's fast path: the whole population at once, for the default perception and codec.

        The codes shown do not depend on the answers, so every table meets the same ones:
        draw them as reset and step do, then score all tables together.
        """
        tables = np.asarray(tables)
        count, entries, m = tables.shape
        rng = np.random.default_rng(seed)
        shown = np.array([int(rng.integers(0, 8)) for _ in range(self.length)])
        t = np.arange(self.length)
        read = shown[t - t % m]  # the code perceived at the decision that started each step's series
        actions = tables[:, read, t % m]
        visited = np.zeros((count, entries), dtype=bool)
        visited[:, read] = True
        return Episodes(
            steps=np.full(count, self.length, dtype=np.int64),
            reward=(actions == shown % 4).sum(axis=1).astype(np.float64),
            terminated=np.ones(count, dtype=bool),
            truncated=np.zeros(count, dtype=bool),
            info={"t": np.full(count, self.length, dtype=np.int64)},
            visited=visited,
        )


class EchoPerception:
    n = 3

    def __call__(self, observation):
        return int(observation)

    def describe(self, code):
        return f"code {code}"


class EchoCodec:
    k = 2
    names = ("zero", "one", "two", "three")

    def decode(self, code):
        return int(code)


class EchoScore:
    def __call__(self, episodes):
        return episodes.reward / np.maximum(episodes.steps, 1)


class Boltzmann:
    def __init__(self, temperature: float = 0.1):
        self.temperature = temperature

    def __call__(self, fitness, count, rng):
        weights = np.exp((fitness - np.max(fitness)) / self.temperature)
        return rng.choice(len(fitness), size=count, p=weights / weights.sum())


class RandomSearch:
    """A baseline engine: every generation is new random genomes, plus the best so far."""

    def __init__(self, *, layout, population, rng, elitism=1, initial=None, **unused):
        self.layout, self.size, self.rng, self.elitism = layout, population, rng, elitism
        self.population = initial if initial is not None else layout.random(population, rng)
        self.generation = 0

    def ask(self):
        return self.population

    def tell(self, fitness):
        best = self.population[np.argsort(-np.asarray(fitness), kind="stable")[: self.elitism]]
        fresh = self.layout.random(self.size - self.elitism, self.rng)
        self.population = np.concatenate([best, fresh])
        self.generation += 1

    def state(self):
        return {"population": self.population, "generation": self.generation,
                "rng": self.rng.bit_generator.state}

    def restore(self, state):
        self.population = np.asarray(state["population"], dtype=np.uint8)
        self.generation = int(state["generation"])
        self.rng.bit_generator.state = state["rng"]


class HalfUniform:
    """HUX: of the positions where the parents differ, swap a random half."""

    def __call__(self, a, b, rng):
        differ = a != b
        keys = np.where(differ, rng.random(a.shape), np.inf)
        half = differ.sum(axis=1) // 2
        order = np.argsort(keys, axis=1)
        mask = np.zeros(a.shape, dtype=bool)
        rows = np.repeat(np.arange(a.shape[0]), half)
        cols = order[np.arange(a.shape[1])[None, :] < half[:, None]]
        mask[rows, cols] = True
        return mask
