import json
from pathlib import Path

import numpy as np

import gaframe
from gaframe import (ActionCodecSpec, CrossoverSpec, EngineSpec, EnvironmentSpec, FitnessSpec,
                     PerceptionSpec, SelectionSpec, TrackerSpec)


@gaframe.hookimpl
def gaframe_environments():
    yield EnvironmentSpec(
        name="echo", factory="gaframe_echo.plugin:EchoEnv",
        summary="answer each 3-bit code with its value mod 4",
        perception="echo-code", codec="echo-actions", fitness="echo-score",
        deterministic=False, options={"length": 16},
    )


@gaframe.hookimpl
def gaframe_perceptions():
    yield PerceptionSpec(name="echo-code", factory="gaframe_echo.plugin:EchoPerception", environments=("echo",))


@gaframe.hookimpl
def gaframe_action_codecs():
    yield ActionCodecSpec(name="echo-actions", factory="gaframe_echo.plugin:EchoCodec", environments=("echo",))


@gaframe.hookimpl
def gaframe_fitness_functions():
    yield FitnessSpec(name="echo-score", factory="gaframe_echo.plugin:EchoScore", environments=("echo",))


@gaframe.hookimpl
def gaframe_selection_schemes():
    yield SelectionSpec(name="boltzmann", factory="gaframe_echo.plugin:Boltzmann",
                        summary="softmax of fitness / temperature")


@gaframe.hookimpl
def gaframe_engines():
    yield EngineSpec(name="random-search", factory="gaframe_echo.plugin:RandomSearch",
                     summary="a fresh random population each generation; the elitism best survive")


@gaframe.hookimpl
def gaframe_crossovers():
    yield CrossoverSpec(name="hux", factory="gaframe_echo.plugin:HalfUniform",
                        summary="swap exactly half of the bits in which the parents differ (CHC)")


class EchoEnv:
    """Shows a random 3-bit code each step; the right answer is code % 4.

    With ``fixed=True`` every episode shows the same codes, whatever the seed: the game
    is then deterministic, and says so, so the kernel caches fitness.
    """

    def __init__(self, length: int = 16, fixed: bool = False):
        self.length = length
        self.fixed = fixed
        self.deterministic = fixed

    def reset(self, *, seed=None, options=None):
        self.rng = np.random.default_rng(0 if self.fixed else seed)
        self.t = 0
        self.code = int(self.rng.integers(0, 8))
        return self.code, {"t": 0}

    def step(self, action):
        reward = float(action == self.code % 4)
        self.t += 1
        self.code = int(self.rng.integers(0, 8))
        return self.code, reward, self.t >= self.length, False, {"t": self.t}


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

    def __init__(self, setup):
        self.layout, self.size, self.rng, self.elitism = setup.layout, setup.population, setup.rng, setup.elitism
        self.population = setup.initial if setup.initial is not None else self.layout.random(self.size, self.rng)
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


@gaframe.hookimpl
def gaframe_trackers():
    yield TrackerSpec(name="jsonl", factory="gaframe_echo.plugin:JsonLines",
                      summary="a JSON line a generation in the run's track.jsonl (option: path)")


class JsonLines:
    """A third party's tracker, as docs/hooks.md shows it: a JSON line a generation."""

    def __init__(self, path=None):
        self.path = path

    def start(self, run, resumed):
        self.path = Path(self.path or (resumed or {}).get("path") or run.path / "track.jsonl")
        self.file = self.path.open("a", encoding="utf-8")
        self.file.write(json.dumps({"start": run.generation, "resumed": resumed is not None,
                                    "env": run.params["env"]}) + "\n")
        return {"path": str(self.path)}  # kept in tracking.json, handed back on resume

    def log(self, stats, fitness):
        self.file.write(json.dumps({**stats.row(), "median": float(np.median(fitness))}) + "\n")

    def finish(self, run, result, files):
        self.file.write(json.dumps({"solved": result.solved, "files": [f.name for f in files]}) + "\n")
        self.file.close()

    def failed(self, run, status):
        self.file.write(json.dumps({"status": status}) + "\n")
        self.file.close()
