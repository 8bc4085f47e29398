"""The kernel 0.2 contract seen from a game: seeds, determinism, validation, batch path, views.

The game here is registered by hand into a registry of the test's own, which is also
how the test shows that a registry the caller passes is used everywhere.
"""

from __future__ import annotations

import sys
import warnings

import numpy as np
import pytest

import gaframe
from gaframe import Episodes, EnvironmentSpec, FitnessSpec, PerceptionSpec, ActionCodecSpec
from gaframe.config import RunConfig
from gaframe.evaluation import Problem
from gaframe.registry import Provider, Registry
from gaframe.run import Run

SEEDS_SEEN: list[tuple[int, int]] = []


class Dice:
    """Guess the parity of a 32-sided die; with ``noisy`` the rolls come from the seed, else they are fixed."""

    def __init__(self, noisy: bool = True, rolls: int = 40, courses: int = 2):
        self.noisy, self.rolls = noisy, rolls
        self.scenarios = courses
        self.deterministic = not noisy  # depends on an option: the attribute wins over the spec

    def _rolls(self, seed, scenario):
        rng = np.random.default_rng(seed if self.noisy else 1234 + scenario)
        return rng.integers(0, 32, size=self.rolls)

    def reset(self, *, seed=None, options=None):
        scenario = (options or {}).get("scenario", 0)
        SEEDS_SEEN.append((scenario, seed))
        self.seq, self.t, self.right = self._rolls(seed, scenario), 0, 0
        return int(self.seq[0]), {"right": 0, "seed": seed}

    def step(self, action):
        self.right += int(action == self.seq[self.t] % 2)
        self.t += 1
        done = self.t >= self.rolls
        return int(self.seq[min(self.t, self.rolls - 1)]), float(done), done, False, {"right": self.right,
                                                                                     "seed": -1}

    def supports_batch(self, perception, codec):
        return type(perception) is Face and type(codec) is Parity

    def rollout_batch(self, tables, *, seed, scenario):
        SEEDS_SEEN.append((scenario, seed))
        seq = self._rolls(seed, scenario)
        n = len(tables)
        guesses = tables[:, seq, 0]
        right = (guesses == seq % 2).sum(axis=1)
        visited = np.zeros((n, tables.shape[1]), bool)
        visited[:, seq] = True
        return Episodes(steps=np.full(n, self.rolls), reward=np.ones(n), terminated=np.ones(n, bool),
                        truncated=np.zeros(n, bool), info={"right": right, "seed": np.full(n, -1)},
                        visited=visited)


class Face:
    n = 5

    def __call__(self, observation):
        return int(observation)


class Parity:
    k = 1
    names = ("even", "odd")

    def decode(self, code):
        return int(code)


class Share:
    def __call__(self, episodes):
        return np.asarray(episodes.info["right"], dtype=float) / episodes.steps


class DicePlugin:
    @gaframe.hookimpl
    def gaframe_environments(self):
        yield EnvironmentSpec(name="dice", factory="test_kernel:Dice", perception="face", codec="parity",
                              fitness="share", deterministic=False)

    @gaframe.hookimpl
    def gaframe_perceptions(self):
        yield PerceptionSpec(name="face", factory="test_kernel:Face", environments=("dice",))

    @gaframe.hookimpl
    def gaframe_action_codecs(self):
        yield ActionCodecSpec(name="parity", factory="test_kernel:Parity")

    @gaframe.hookimpl
    def gaframe_fitness_functions(self):
        yield FitnessSpec(name="share", factory="test_kernel:Share")


@pytest.fixture
def registry(monkeypatch):
    """The installed plugins plus the dice game, in a registry that is not the process-wide one."""
    monkeypatch.setitem(sys.modules, "test_kernel", sys.modules[__name__])
    from gaframe import builtin

    reg = Registry()
    reg.register(builtin, "gaframe:builtin", Provider("gaframe", gaframe.__version__))
    reg.load_entry_points()
    reg.register(DicePlugin(), "dice", Provider("dice-game", "1.0"))
    SEEDS_SEEN.clear()
    return reg


def config(**kw):
    base = dict(env="dice", evaluator="serial", population=12, generations=3, seed=5, target=1.0)
    return RunConfig(**{**base, **kw})


def test_the_registry_a_caller_passes_is_used_everywhere(registry, tmp_path):
    from gaframe.registry import get_registry

    assert "dice" not in get_registry().names("environment")
    result = Run(config(), tmp_path / "r", registry=registry).execute()
    assert result.generations == 3 and (tmp_path / "r" / "result.json").exists()


def test_every_scenario_and_episode_gets_its_own_seed_and_every_genome_the_same(registry):
    task = Problem.of(config(episodes=3).resolved(registry), registry).build()
    seeds = task.seeds(99)
    assert [s for s, _ in seeds] == [0, 0, 0, 1, 1, 1]
    assert len({seed for _, seed in seeds}) == 6  # distinct for every scenario and episode
    assert task.seeds(99) == seeds and task.seeds(100) != seeds
    genomes = task.layout.random(4, np.random.default_rng(0))
    SEEDS_SEEN.clear()
    task.evaluate(genomes, 99)
    assert SEEDS_SEEN == seeds  # the batch path: one call per episode, the whole population in it
    task.fast = False
    SEEDS_SEEN.clear()
    task.evaluate(genomes, 99)
    assert SEEDS_SEEN == [pair for pair in seeds for _ in range(4)]  # common random numbers


def test_a_noisy_game_is_rescored_on_held_out_seeds(registry, tmp_path):
    run = Run(config(validation=30, generations=6), tmp_path / "r", registry=registry)
    result = run.execute()
    assert result.validation_evaluations == 30 and not result.deterministic
    # the held-out score is the elitist's mean over 30 fresh evaluations, recomputed here
    from gaframe.run import validation_seed

    again = np.mean([run.task.evaluate(run.best_genome[None], validation_seed(5, i))[0] for i in range(30)])
    assert result.validation_fitness == pytest.approx(again)
    assert result.evaluations == 12 * 6  # not deterministic: nothing is cached


def test_determinism_may_depend_on_the_options_and_a_deterministic_game_is_cached(registry, tmp_path):
    noisy = Run(config(generations=8), tmp_path / "a", registry=registry).execute()
    fixed = Run(config(generations=8, options={"env": {"noisy": False}}), tmp_path / "b",
                registry=registry).execute()
    assert fixed.deterministic and fixed.validation_fitness is None and fixed.validation_evaluations == 0
    assert noisy.evaluations == 12 * 8
    # the elite and unchanged children of a deterministic game are not played again
    assert fixed.evaluations < 12 * fixed.generations
    uncached = Run(config(generations=8, options={"env": {"noisy": False}}), tmp_path / "c", registry=registry)
    uncached.deterministic = False
    plain = uncached.execute()
    history = lambda d: [l.split(",")[1:4] for l in (d / "history.csv").read_text().splitlines()]  # noqa: E731
    assert history(tmp_path / "b") == history(tmp_path / "c")  # the cache changes no fitness
    assert plain.evaluations == 12 * plain.generations


def test_the_path_that_ran_is_recorded_and_forcing_the_reference_path_says_so_once(registry, tmp_path):
    batch = Run(config(), tmp_path / "a", registry=registry).execute()
    assert batch.evaluation_path == "batch"
    with pytest.warns(UserWarning, match=r"playing one episode at a time \(--rollout reference\)") as caught:
        reference = Run(config(rollout="reference"), tmp_path / "b", registry=registry).execute()
    assert reference.evaluation_path == "reference"
    assert sum("--rollout reference" in str(w.message) for w in caught) == 1
    # both paths play the same episodes: the same history
    history = lambda d: [l.split(",")[1:4] for l in (d / "history.csv").read_text().splitlines()]  # noqa: E731
    assert history(tmp_path / "a") == history(tmp_path / "b")


def test_a_perception_the_batch_path_does_not_implement_is_played_by_the_reference_path(registry, tmp_path):
    class Subclass(Face):
        def __call__(self, observation):
            return 31 - int(observation)

    registry.register(type("Extra", (), {"gaframe_perceptions": gaframe.hookimpl(
        lambda self: [PerceptionSpec(name="reversed-face", factory="test_kernel:Reversed")])})(),
        "extra", Provider("extra", "1"))
    sys.modules[__name__].Reversed = Subclass
    result = Run(config(perception="reversed-face"), tmp_path / "r", registry=registry).execute()
    assert result.evaluation_path == "reference"
    with pytest.raises(gaframe.GaframeError, match="its batch path does not play perception 'reversed-face'"):
        Run(config(perception="reversed-face", rollout="batch"), registry=registry)


def test_observers_see_a_read_only_view(registry, tmp_path):
    seen = []

    class Observer:
        @gaframe.hookimpl
        def gaframe_generation_done(self, run, stats):
            seen.append((run.generation, run.best_fitness, len(run.history), run.evaluation_path,
                         run.config.env, run.path.name))
            with pytest.raises(AttributeError, match="read-only"):
                run.best_fitness = 2.0

    registry.manager.register(Observer(), name="observer")
    Run(config(), tmp_path / "r", registry=registry).execute()
    assert [s[0] for s in seen] == [1, 2, 3] and [s[2] for s in seen] == [1, 2, 3]
    assert all(s[3] == "batch" and s[4] == "dice" and s[5] == "r" for s in seen)


def test_an_old_observer_reading_run_task_still_works_with_a_deprecation(registry, tmp_path):
    class OldObserver:
        @gaframe.hookimpl
        def gaframe_run_started(self, run):
            assert run.task.layout.n == 5 and run.directory.path.name == "r" and run.layout.k == 1

    registry.manager.register(OldObserver(), name="old")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        Run(config(), tmp_path / "r", registry=registry).execute()
    assert any("test_kernel: run.task in an observer hook is deprecated" in str(w.message) for w in caught)
