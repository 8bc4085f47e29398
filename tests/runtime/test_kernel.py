"""The kernel 0.2 contract seen from a game: seeds, determinism, validation, batch path, views.

The game here is registered by hand into a registry of the test's own, which is also
how the test shows that a registry the caller passes is used everywhere.
"""

from __future__ import annotations

import json
import sys
import warnings

import numpy as np
import pytest

import gaframe
from gaframe import ActionCodecSpec, EnvironmentSpec, Episodes, FitnessSpec, PerceptionSpec
from gaframe.runtime.config import RunConfig
from gaframe.runtime.directory import RunDirectory
from gaframe.runtime.loop import Search
from gaframe.runtime.problem import Problem
from gaframe.runtime.registry import Provider, Registry
from gaframe.runtime.run import Run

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
        yield PerceptionSpec(name="face", factory="test_kernel:Face", environments=("dice", "track", "no-draw", "blank-draw"))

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
    from gaframe.runtime import builtin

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
    from gaframe.runtime.registry import get_registry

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
    from gaframe.runtime.seeds import validation_seed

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
    uncached.search.evaluation.deterministic = False  # the fitness cache off, nothing else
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


# -- a game whose scenarios the kernel owns, and components that break at the edges of a run ------------------
class Track(Dice):
    """Dice on one course; the ``wild`` course is noisy, every other is fixed."""

    def __init__(self, course: str = "calm", rolls: int = 40):
        super().__init__(noisy=course == "wild", rolls=rolls, courses=1)
        del self.scenarios  # the kernel owns the scenarios
        self.course = gaframe.one_scenario(course, "course", "track")
        self.label = f"track {self.course}"

    def rollout_batch(self, tables, *, seed):
        return super().rollout_batch(tables, seed=seed, scenario=0)

    def reset(self, *, seed=None, options=None):
        assert options is None  # a game of the kernel's scenarios gets no scenario option
        return super().reset(seed=seed, options=None)


class BadDescribe(Face):
    def describe(self, code):
        return code  # not a str


class NoDraw(Track):
    def draw(self, episodes, path, envs=None):
        raise RuntimeError("the picture broke")


class BlankDraw(Track):
    def draw(self, episodes, path, envs=None):
        pass  # forgets to write the picture


class Stuck:
    """An engine whose tell() forgets to count the generation."""

    def __init__(self, setup):
        self.setup, self.generation = setup, 0
        self.population = setup.layout.random(setup.population, setup.rng)

    def ask(self):
        return self.population

    def tell(self, fitness):
        pass

    def state(self):
        return {"population": self.population, "generation": self.generation}

    def restore(self, state):
        pass


class OpaqueState(Stuck):
    def tell(self, fitness):
        self.generation += 1

    def state(self):
        return {"population": self.population, "generation": self.generation, "rng": object()}


class Edges:
    @gaframe.hookimpl
    def gaframe_environments(self):
        yield EnvironmentSpec(name="track", factory="test_kernel:Track", perception="face", codec="parity",
                              fitness="share", scenario_option="course", deterministic=True)
        yield EnvironmentSpec(name="no-draw", factory="test_kernel:NoDraw", perception="face", codec="parity",
                              fitness="share", scenario_option="course")
        yield EnvironmentSpec(name="blank-draw", factory="test_kernel:BlankDraw", perception="face", codec="parity",
                              fitness="share", scenario_option="course")

    @gaframe.hookimpl
    def gaframe_perceptions(self):
        yield PerceptionSpec(name="bad-describe", factory="test_kernel:BadDescribe")

    @gaframe.hookimpl
    def gaframe_engines(self):
        from gaframe import EngineSpec

        yield EngineSpec(name="stuck", factory="test_kernel:Stuck")
        yield EngineSpec(name="opaque-state", factory="test_kernel:OpaqueState")


@pytest.fixture
def edges(registry):
    registry.register(Edges(), "edges", Provider("edges", "2.0"))
    return registry


def test_kernel_scenarios_and_episodes_each_get_their_own_seed(edges):
    task = Problem.of(config(env="track", episodes=2, options={"env": {"course": "a,b,wild"}}).resolved(edges),
                      edges).build()
    assert task.scenarios == 3 and [task.scenario_name(s) for s in range(3)] == ["track a", "track b", "track wild"]
    SEEDS_SEEN.clear()
    task.evaluate(task.layout.random(3, np.random.default_rng(0)), 11)
    assert [seed for _, seed in SEEDS_SEEN] == [seed for _, seed in task.seeds(11)]
    assert len({seed for _, seed in SEEDS_SEEN}) == 6


def test_a_game_is_deterministic_only_if_every_scenario_is(edges):
    def deterministic(courses):
        return Problem.of(config(env="track", options={"env": {"course": courses}}).resolved(edges),
                          edges).build().deterministic

    assert deterministic("calm,other") and not deterministic("calm,wild") and not deterministic("wild,calm")


@pytest.mark.parametrize("settings, message", [
    (dict(env="track", perception="bad-describe"),
     "perception 'bad-describe' (edges 2.0): describe(0) must return a str, got 0"),
    (dict(env="no-draw"), "environment 'no-draw' (edges 2.0): raised RuntimeError: the picture broke in draw"),
    (dict(env="track", engine="stuck"), "engine 'stuck' (edges 2.0): tell() must advance generation by one"),
    (dict(env="track", engine="opaque-state"),
     "engine 'opaque-state' (edges 2.0): raised TypeError: cannot write object as JSON in state()"),
])
def test_a_component_failing_at_the_edges_of_a_run_is_named_in_one_line(edges, tmp_path, settings, message):
    with pytest.raises(gaframe.PluginError) as info:
        Run(config(**settings), tmp_path / "r", registry=edges).execute()
    assert message in str(info.value) and "\n" not in str(info.value)


def test_a_draw_that_writes_nothing_is_said_not_silent(edges, tmp_path):
    with pytest.warns(UserWarning, match=r"environment 'blank-draw' \(edges 2.0\): draw\(episodes, path\) wrote "
                                         r"nothing, so the run has no trajectory.png"):
        result = Run(config(env="blank-draw"), tmp_path / "r", registry=edges).execute()
    assert (tmp_path / "r" / "result.json").exists() and not (tmp_path / "r" / "trajectory.png").exists()
    assert result.generations >= 1


def test_an_observer_that_raises_is_named_and_a_first_generation_failure_leaves_nothing(edges, tmp_path):
    class Broken:
        @gaframe.hookimpl
        def gaframe_generation_done(self, run, stats):
            raise ValueError("observer bug")

    edges.manager.register(Broken(), name="broken-observer")
    with pytest.raises(gaframe.PluginError, match=r"observer bug in gaframe_generation_done \(at test_kernel.py"):
        Run(config(env="track"), tmp_path / "r", registry=edges).execute()
    assert (tmp_path / "r" / "checkpoint.npz").exists()  # it broke after generation 1's checkpoint
    with pytest.raises(gaframe.PluginError, match="no run directory was kept"):
        Run(config(env="track", engine="opaque-state"), tmp_path / "s", registry=edges).execute()
    assert not (tmp_path / "s").exists()


class SizedFace(Face):
    """A perception that reads its width from the game it is built for."""

    def __init__(self, env):
        self.n = 5 if env.rolls >= 40 else 4


def test_a_component_factory_that_takes_env_gets_the_built_game(registry):
    registry.register(type("Sized", (), {"gaframe_perceptions": gaframe.hookimpl(
        lambda self: [PerceptionSpec(name="sized-face", factory="test_kernel:SizedFace")])})(),
        "sized", Provider("sized", "1"))
    task = Problem.of(config(perception="sized-face").resolved(registry), registry).build()
    assert task.perception.n == 5 and task.layout.n == 5
    with pytest.raises(gaframe.GaframeError, match="has no option 'env'"):
        Problem.of(config(options={"perception": {"env": 1}}).resolved(registry), registry).build()


BUILT: list[int] = []


class CountedDice(Dice):
    def __init__(self, **kw):
        BUILT.append(1)
        super().__init__(**kw)


def test_a_serial_run_builds_its_game_once_and_a_worker_builds_its_own(registry, monkeypatch, tmp_path):
    import pickle

    monkeypatch.setattr(sys.modules[__name__], "Dice", CountedDice)
    BUILT.clear()
    run = Run(config(evaluator="serial"), tmp_path / "r", registry=registry)
    run.execute()
    # the run's task (probe, final replay, validation) and the serial evaluator's are one
    assert sum(BUILT) == 1
    problem = run.problem
    assert problem.task() is run.task
    again = pickle.loads(pickle.dumps(problem))  # what a process worker gets: no built task with it
    assert "_task" not in again.__dict__ and again == problem and again.registry is None
    object.__setattr__(again, "registry", registry)  # a worker's own registry: here, the test's
    assert again.task() is not run.task and sum(BUILT) == 2


def perfect(bits: np.ndarray) -> bool:
    """The dice table that guesses every face's parity right (32 faces, one bit each)."""
    return bool(np.array_equal(np.asarray(bits, dtype=np.uint8), np.arange(32) % 2))


def test_on_a_noisy_game_one_lucky_episode_is_not_a_solution(registry, tmp_path, monkeypatch):
    # 20 rolls of 32 faces: a table wrong on a face or two often scores 1.0 on one seed's rolls
    settings = dict(population=40, generations=300, seed=3, options={"env": {"rolls": 20}})
    run = Run(config(**settings), tmp_path / "r", registry=registry)
    result = run.execute()
    assert result.solved and result.solved_on == "held-out" and perfect(run.best_genome)
    assert result.validation_fitness == 1.0  # the seeds it was held to
    assert result.confirmation_evaluations >= 100 and result.confirmation_evaluations % 100 == 0
    saved = json.loads((tmp_path / "r" / "result.json").read_text())
    assert saved["solved_on"] == "held-out" and saved["confirmation_evaluations"] == result.confirmation_evaluations
    # the rule before: the first table with one lucky episode was taken for a solution
    monkeypatch.setattr(Search, "hold", lambda self, genome, fitness, seed, generation:
                        setattr(self, "generation_solved", generation))
    lucky = Run(config(**settings), tmp_path / "old", registry=registry)
    old = lucky.execute()
    assert old.solved and old.generation_solved < result.generation_solved and not perfect(lucky.best_genome)
    assert old.validation_fitness < 1.0


def max_held(run_dir) -> float:
    """The best held-out mean of a run's candidates, from its checkpoint."""
    meta = RunDirectory.open(run_dir).read_checkpoint()[1]
    return meta["confirm"]["held"][0]


def test_a_candidate_that_failed_is_not_held_again_and_a_resume_knows_it(registry, tmp_path):
    settings = dict(population=40, generations=40, seed=3, options={"env": {"rolls": 20}})
    whole = Run(config(**settings), tmp_path / "whole", registry=registry).execute()
    assert whole.confirmation_evaluations >= 200  # several candidates: each held once, a failure never again
    assert whole.validation_fitness == max_held(tmp_path / "whole")
    assert whole.generation_solved is None or whole.generation_solved > 20  # the resume below plays on
    cut = Run(config(**{**settings, "generations": 20}), tmp_path / "cut", registry=registry)
    cut.execute()
    resumed = Run.resume(tmp_path / "cut", generations=40, registry=registry)
    again = resumed.execute()
    strip = lambda rows: [{k: v for k, v in r.items() if k != "seconds"} for r in rows]  # noqa: E731
    assert strip(resumed.history) == strip(Run.load(tmp_path / "whole", registry=registry).history)
    assert again.confirmation_evaluations == whole.confirmation_evaluations
    assert again.generation_solved == whole.generation_solved
