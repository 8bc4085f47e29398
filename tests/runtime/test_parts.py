"""The three parts of a run, each alone: composing (once, frozen), the loop (no files) and the
recorder (no engine). ``tests/runtime/test_run.py`` drives them together as ``gaframe run`` does."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from gaframe import GaframeError
from gaframe.runtime.cache import FitnessCache
from gaframe.runtime.compose import Composition, compose
from gaframe.runtime.config import RunConfig
from gaframe.runtime.directory import RunDirectory, json_default
from gaframe.runtime.loop import Search, Snapshot
from gaframe.runtime.recorder import Recorder
from gaframe.runtime.run import Run

MAZE = RunConfig(env="maze", series_length=3, population=30, generations=8, seed=4, evaluator="serial")


def played(search: Search) -> list[dict]:
    return [{k: v for k, v in row.items() if k != "seconds"} for row in search.history]


# -- composing ----------------------------------------------------------------------------------
def test_compose_resolves_the_configuration_and_builds_every_part():
    parts = compose(RunConfig(env="maze", seed=1))
    assert isinstance(parts, Composition)
    cfg = parts.config
    # defaults filled in and qualified, as config.toml records them
    assert cfg.engine.endswith("generational") and cfg.selection.endswith("tournament")
    assert cfg.evaluator is not None
    assert parts.layout.genome_length == parts.task.layout.genome_length > 0
    assert parts.setup().population == 100 and parts.setup().mutation is parts.mutation
    assert set(parts.versions()) >= {"gaframe", "gaframe-maze", "gaframe-ga", "gaframe-selection"}


def test_a_composition_is_frozen():
    parts = compose(MAZE)
    with pytest.raises(dataclasses.FrozenInstanceError):
        parts.config = MAZE  # type: ignore[misc]


def test_compose_refuses_a_mistake_before_anything_exists(tmp_path):
    with pytest.raises(GaframeError, match="selection"):
        compose(MAZE.replace(selection="tournamnet"))
    with pytest.raises(GaframeError, match="test="):
        compose(MAZE.with_options({"env": {"test": "no-such-map"}}))
    assert list(tmp_path.iterdir()) == []


def test_each_engine_from_a_composition_is_new_and_seeded_alike():
    parts = compose(MAZE)
    first, again = parts.engine(), parts.engine()
    assert first is not again
    assert np.array_equal(first.ask(), again.ask())


def test_a_later_round_starts_from_the_elitist():
    parts = compose(MAZE)
    elitist = parts.layout.random(1, np.random.default_rng(0))[0]
    population = parts.engine(2, elitist).ask()
    assert np.array_equal(population[0], elitist)
    assert not np.array_equal(population, parts.engine(2, 1 - elitist).ask())


# -- the loop ---------------------------------------------------------------------------------
def test_the_loop_plays_generations_without_writing_anything(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    search = Search(compose(MAZE))
    evaluator = search.composition.evaluator()
    seen = []
    search.run(evaluator, lambda stats: seen.append(stats.generation) and False)
    evaluator.close()
    assert seen == [row["generation"] for row in search.history] == list(range(1, len(seen) + 1))
    assert 1 <= len(seen) <= MAZE.generations
    assert search.best_fitness == max(row["best"] for row in search.history)
    assert search.generation_solved is None or search.best_fitness >= MAZE.target
    assert list(tmp_path.iterdir()) == []  # no run directory, no file


def test_the_loop_stops_when_told_and_is_deterministic():
    def play(stop_at: int) -> Search:
        search = Search(compose(MAZE.replace(target=1.0, generations=6)))
        evaluator = search.composition.evaluator()
        search.run(evaluator, lambda stats: stats.generation >= stop_at)
        evaluator.close()
        return search

    short, again = play(2), play(2)
    assert len(short.history) == 2 or short.generation_solved is not None
    assert played(short) == played(again)
    assert np.array_equal(short.best_genome, again.best_genome)


def test_a_restored_search_continues_exactly():
    cfg = MAZE.replace(generations=6)
    whole = Search(compose(cfg))
    evaluator = whole.composition.evaluator()
    whole.run(evaluator, lambda stats: False)

    cut = Search(compose(cfg))
    cut.run(evaluator, lambda stats: stats.generation >= 3)
    snap = cut.snapshot()
    meta = {"best_fitness": snap.best_fitness, "best_seed": snap.best_seed, "generation_solved": snap.generation_solved,
            "evaluations": snap.evaluations, "elapsed": snap.elapsed, "history": cut.history[:snap.rows],
            "rounds": {"round": snap.round, "start": snap.round_start, "improved_at": snap.improved_at,
                       "starts": list(snap.round_starts)}}
    engine = {k: v.copy() if isinstance(v, np.ndarray) else json.loads(json.dumps(v, default=json_default))
              for k, v in snap.engine.items()}  # as a checkpoint gives it back
    cache = FitnessCache.from_packed(snap.cache.packed(), snap.cache.values, cut.composition.layout.genome_length)
    resumed = Search(compose(cfg))
    resumed.restore(engine, snap.best_genome.copy(), meta, cache)
    resumed.run(evaluator, lambda stats: False)
    evaluator.close()
    assert played(resumed) == played(whole)
    assert resumed.evaluations == whole.evaluations


# -- the recorder -----------------------------------------------------------------------------
def snapshot(generation: int, engine: dict | None = None) -> Snapshot:
    genome = np.arange(16, dtype=np.uint8) % 2
    return Snapshot(engine if engine is not None else {"population": np.zeros((2, 16), np.uint8), "generation": generation},
                    genome, FitnessCache(genome[None, :], np.array([0.5])), 0.5, 7, None, 2 * generation, 0.1,
                    1, 0, 0, (0,), generation)


def history(rows: int) -> list[dict]:
    return [{"generation": g, "best": 0.5, "mean": 0.25, "std": 0.1, "evaluations": 2 * g, "seconds": 0.1, "round": 1}
            for g in range(1, rows + 1)]


def test_the_recorder_writes_a_checkpoint_and_history_from_plain_data(tmp_path):
    directory = RunDirectory.create(tmp_path / "run", MAZE.to_toml())
    recorder = Recorder(directory, MAZE, None, "engine 'plain'")
    rows = history(3)
    recorder.take(snapshot(3), rows)  # no at_most_every: written now
    assert recorder.checkpointed == 3 and not recorder.pending
    arrays, meta = directory.read_checkpoint()
    assert meta["history"] == rows and meta["engine"] == {"generation": 3}
    assert arrays["engine.population"].shape == (2, 16)
    assert (tmp_path / "run" / "history.csv").read_text().count("\n") == 4


def test_the_recorder_writes_at_most_every_so_often_and_flushes_the_rest(tmp_path):
    directory = RunDirectory.create(tmp_path / "run", MAZE.to_toml())
    recorder = Recorder(directory, MAZE, None, "engine 'plain'")
    rows = history(5)
    for generation in range(1, 6):
        recorder.take(snapshot(generation), rows, at_most_every=3600.0)
    assert recorder.checkpointed is None and recorder.pending  # an hour has not passed
    recorder.flush(background=True)
    recorder.join()
    assert recorder.checkpointed == 5
    assert directory.read_checkpoint()[1]["history"] == rows


def test_the_recorder_refuses_an_engine_state_a_file_cannot_hold(tmp_path):
    directory = RunDirectory.create(tmp_path / "run", MAZE.to_toml())
    recorder = Recorder(directory, MAZE, None, "engine 'odd' (odd 1.0)")
    with pytest.raises(GaframeError, match=r"engine 'odd' \(odd 1.0\).*numpy arrays and JSON values"):
        recorder.take(snapshot(1, {"rng": object()}), history(1))


def test_the_parts_together_are_a_run(tmp_path):
    run = Run(MAZE, out=tmp_path / "run")
    assert run.composition.config is run.config and run.search.engine is run.engine
    result = run.execute()
    assert result.generations == run.search.generation == len(run.history)
    assert run.recorder is not None and run.recorder.checkpointed == result.generations


@pytest.mark.parametrize("env", ["platformer", "maze"])
def test_a_population_played_in_blocks_scores_as_played_at_once(monkeypatch, env):
    """Large populations are decoded and played a block at a time (memory follows the block): the same
    values, bit for bit, as one block, for the fitness and for what an engine that wants more sees."""
    from gaframe.runtime import problem as problem_module
    from gaframe.runtime.config import RunConfig
    from gaframe.runtime.problem import Problem

    config = RunConfig(env=env, seed=1).resolved()
    task = Problem.of(config).build()
    genomes = task.layout.random(37, np.random.default_rng(5))
    whole = task.evaluate(genomes, seed=11)
    seen_whole = task.outcome(genomes, 11, ("behaviour", "usage", "info"))
    monkeypatch.setattr(problem_module, "DECODE_BYTES", task.layout.entries * task.layout.m * 8 * 5)
    assert len(task.blocks(37)) == 8  # 7 blocks of 5 and one of 2
    np.testing.assert_array_equal(task.evaluate(genomes, seed=11), whole)
    fitness, seen = task.outcome(genomes, 11, ("behaviour", "usage", "info"))
    np.testing.assert_array_equal(fitness, seen_whole[0])
    np.testing.assert_array_equal(seen.behaviour, seen_whole[1].behaviour)
    np.testing.assert_array_equal(seen.usage, seen_whole[1].usage)
    assert seen.info.keys() == seen_whole[1].info.keys()


def test_a_game_suggests_what_a_run_leaves_unset_and_the_users_settings_win():
    from types import SimpleNamespace

    from gaframe.runtime.compose import with_suggestions
    from gaframe.runtime.registry import get_registry

    registry = get_registry()

    def task(**suggested):
        return SimpleNamespace(env=SimpleNamespace(suggested_settings=suggested), who=lambda kind: "game 'g'")

    bare = RunConfig(env="maze")
    cfg = with_suggestions(bare, task(engine="plus-selection", mutation_rate=0.01, generations=300), registry)
    assert (cfg.engine, cfg.mutation_rate, cfg.generations) == ("gaframe-ga:plus-selection", 0.01, 300)
    cfg = with_suggestions(bare.replace(engine="generational"), task(engine="plus-selection", mutation_rate=0.01),
                           registry)
    assert (cfg.engine, cfg.mutation_rate, cfg.generations) == ("generational", 0.05, 100)  # the rate goes with it
    with pytest.warns(UserWarning, match="suggests the engine 'no-such-engine', which is not installed"):
        cfg = with_suggestions(bare, task(engine="no-such-engine", mutation_rate=0.01), registry)
    assert (cfg.engine, cfg.mutation_rate) == ("gaframe-ga:generational", 0.05)
    assert with_suggestions(bare, task(), registry).replace(seed=None) == bare.replace(
        engine="gaframe-ga:generational", mutation="gaframe-ga:bitflip", mutation_rate=0.05, generations=100)
    # a suggested mutation operator goes with the suggested engine, and the user's own wins
    cfg = with_suggestions(bare, task(engine="plus-selection", mutation="entry", mutation_rate=0.02), registry)
    assert (cfg.engine, cfg.mutation, cfg.mutation_rate) == ("gaframe-ga:plus-selection", "gaframe-ga:entry", 0.02)
    cfg = with_suggestions(bare.replace(engine="generational"), task(engine="plus-selection", mutation="entry"),
                           registry)
    assert cfg.mutation == "gaframe-ga:bitflip"
    cfg = with_suggestions(bare.replace(mutation="bitflip"), task(engine="plus-selection", mutation="entry"),
                           registry)
    assert (cfg.engine, cfg.mutation) == ("gaframe-ga:plus-selection", "bitflip")
    with pytest.warns(UserWarning, match="suggests the mutation 'no-such-mutation', which is not installed"):
        cfg = with_suggestions(bare, task(engine="plus-selection", mutation="no-such-mutation"), registry)
    assert cfg.mutation == "gaframe-ga:bitflip"
    with pytest.raises(GaframeError, match="suggested_settings must be a dict with keys among"):
        with_suggestions(bare, task(population=5), registry)


def test_a_checkpoint_keeps_bits_packed_and_gives_them_back_as_they_were(tmp_path):
    directory = RunDirectory.create(tmp_path / "run", MAZE.to_toml())
    rng = np.random.default_rng(0)
    population = rng.integers(0, 2, size=(50, 8192), dtype=np.uint8)  # 50 tables of 8192 bits
    counts = rng.integers(0, 5, size=(50, 8192), dtype=np.uint8)  # bytes, not bits: kept as they are
    meta = {"engine": {}, "best_fitness": 0.5, "best_seed": 1, "generation_solved": None, "evaluations": 1,
            "elapsed": 0.0}
    directory.write_checkpoint({"engine.population": population, "engine.counts": counts,
                                "best_genome": population[3]}, meta)
    with np.load(tmp_path / "run" / "checkpoint.npz") as data:
        assert sorted(data.files) == ["best_genome.bits8192", "engine.counts", "engine.population.bits8192", "meta"]
        assert data["engine.population.bits8192"].shape == (50, 1024)  # 8 bits a byte
    arrays, _ = directory.read_checkpoint()
    assert sorted(arrays) == ["best_genome", "engine.counts", "engine.population"]
    for name, array in (("engine.population", population), ("engine.counts", counts), ("best_genome", population[3])):
        assert arrays[name].dtype == np.uint8 and np.array_equal(arrays[name], array), name
    # a checkpoint from before packing (plain arrays) reads as it did
    with open(tmp_path / "run" / "checkpoint.npz", "wb") as fh:
        np.savez(fh, meta=np.array(json.dumps(meta)), **{"engine.population": population, "best_genome": population[3]})
    assert np.array_equal(directory.read_checkpoint()[0]["engine.population"], population)
