"""One run: its composition, its search and its run directory, put together.

:class:`Run` is what ``gaframe run``, ``gaframe resume`` and ``gaframe.evolve`` drive. Each of its
parts is one idea with a module of its own:

- :func:`~gaframe.runtime.compose.compose`: the configuration resolved and every part built and
  checked, before anything is written (a user's mistake costs one line and no file);
- :class:`~gaframe.runtime.loop.Search`: the generation loop (ask, evaluate, tell, rounds, stop
  rules), which knows nothing of files;
- :class:`~gaframe.runtime.recorder.Recorder`: the run directory (checkpoints in the background,
  history, the final files), which knows nothing of the engine.

``Run`` adds what joins them: the observer hooks, the replay of the elitist and its validation at
the end, and what is left behind when something fails. Resuming from a checkpoint is
:mod:`gaframe.runtime.resume`'s.
"""

from __future__ import annotations

import dataclasses
import shutil
import sys
from pathlib import Path
from typing import Any, Callable

import numpy as np

from gaframe.contract.checks import raised
from gaframe.contract.errors import GaframeError, PluginError, extended
from gaframe.contract.observed import GenerationStats, RunResult, RunView
from gaframe.runtime import resume as resuming
from gaframe.runtime.compose import Composition, compose
from gaframe.runtime.config import RunConfig
from gaframe.runtime.directory import RunDirectory, default_run_path, file_error
from gaframe.runtime.elitist import describe_elitist
from gaframe.runtime.loop import Search
from gaframe.runtime.recorder import CHECKPOINT_SECONDS, Recorder
from gaframe.runtime.registry import Registry
from gaframe.runtime.seeds import validation_seed
from gaframe.runtime.tracking import Tracking


def failing() -> bool:
    """An exception (not Ctrl-C or SIGTERM) is on its way out."""
    exc = sys.exc_info()[1]
    return exc is not None and not isinstance(exc, (KeyboardInterrupt, SystemExit))


def _read(part: str, name: str) -> property:
    return property(lambda self: getattr(getattr(self, part), name))


class Run:
    """A fully resolved, validated run. Nothing is written until :meth:`execute`."""

    def __init__(
        self,
        config: RunConfig,
        out: str | Path | None = None,
        *,
        registry: Registry | None = None,
        seed_from: str | Path | None = None,
        progress: Callable[[GenerationStats], None] | None = None,
        on_generation: Callable[[GenerationStats], Any] | None = None,
        write: bool = True,
        _directory: RunDirectory | None = None,
    ) -> None:
        """``write=False`` keeps the run in memory: no directory, no checkpoint, no files
        until :meth:`save`. ``on_generation(stats)`` is called after each generation and
        stops the run by returning True."""
        self.composition: Composition = compose(config, registry, seed_from)
        self.search = Search(self.composition)
        self.tracking = Tracking(self.config, self.registry)
        self.search.keep_fitness = bool(self.tracking)  # a tracker sees each generation's fitness
        self.seed_from = self.composition.seed_from
        self.progress = progress
        self.on_generation = on_generation
        self.write = write
        self.result: RunResult | None = None
        self.elitist: dict[str, Any] | None = None
        self.episodes: list[Any] = []
        self._out = Path(out) if out is not None else None
        if self._out is not None:
            RunDirectory.check_new(self._out)
        self.directory: RunDirectory | None = None
        self.recorder: Recorder | None = None
        if _directory is not None:
            self._attach(_directory)
        self.view = RunView(self)

    # what the parts hold, read through (observers, the API and the tools read these)
    registry = _read("composition", "registry")
    config = _read("composition", "config")
    problem = _read("composition", "problem")
    task = _read("composition", "task")
    test_task = _read("composition", "test_task")
    layout = _read("composition", "layout")
    deterministic = _read("composition", "deterministic")
    engine_label = _read("composition", "engine_label")
    engine = _read("search", "engine")
    history = _read("search", "history")
    best_genome = _read("search", "best_genome")
    best_fitness = _read("search", "best_fitness")
    best_seed = _read("search", "best_seed")
    generation_solved = _read("search", "generation_solved")
    evaluations = _read("search", "evaluations")
    elapsed = _read("search", "elapsed")
    generation = _read("search", "generation")
    round = _read("search", "round")
    round_starts = _read("search", "round_starts")
    exhausted = _read("search", "exhausted")

    def _attach(self, directory: RunDirectory) -> None:
        self.directory = directory
        self.recorder = Recorder(directory, self.config, self.seed_from, self.engine_label)

    def versions(self) -> dict[str, str]:
        return self.composition.versions()

    def lengthen(self, generations: int) -> None:
        """Let the run go on to ``generations`` generations a round (``Result.resume``): the same
        composition with that limit, for the search and the recorder too."""
        config = self.config.replace(generations=generations)
        self.composition = dataclasses.replace(self.composition, config=config)
        self.search.composition, self.search.config = self.composition, config
        if self.recorder is not None:
            self.recorder.config = config

    # -- the run ------------------------------------------------------------------------------
    def execute(self) -> RunResult:
        cfg = self.config
        # the evaluator first: a cluster that cannot be reached must leave nothing behind
        evaluator = self.composition.evaluator()
        hook = self.registry.hook()
        created = self.directory is None
        looped = False
        try:
            if self.directory is None and self.write:
                self._attach(RunDirectory.create(self._out or default_run_path(cfg.env.rpartition(":")[2]),
                                                 cfg.to_toml()))
            if self.directory is not None:
                self.directory.lock()
            if self.tracking:
                self.tracking.start(self.view, self.directory.path if self.directory is not None else None)
            self._observe(hook, "gaframe_run_started")
            self.search.run(evaluator, self._after_generation(hook))
            # every stop: the last generation's state, written while the elitist is replayed and drawn
            if self.recorder is not None:
                if not self.recorder.pending and self.history:
                    # nothing played here (a resume of a run killed during its final writes): history.csv
                    # may lag its checkpoint's, whose history this run holds: write it before the final files
                    self.recorder.write_history(self.history)
                self.recorder.flush(background=True)
            looped = True
        except PluginError as exc:
            self._flush(quiet=True)  # the last finished generation's, before saying which
            raise self._failed(exc, created) from exc.__cause__
        except OSError as exc:  # a full disk, a folder made read-only under the run
            raise self._failed(file_error(exc), created) from None
        finally:
            if not looped:
                self._flush(quiet=True)  # Ctrl-C, SIGTERM, any error: the last finished generation's
                if self.tracking.started:
                    self.tracking.failed(self.view, "failed" if failing() else "interrupted")
            evaluator.close()
            if not looped and self.directory is not None:  # failed or interrupted: let the next writer in
                self.directory.unlock()
        try:
            result = self._finish()
            self._join()  # the last checkpoint is on disk before the run is done
        except PluginError as exc:  # replaying the elitist for the files: the checkpoint stands
            self._join(quiet=True)
            raise self._failed(exc, created) from exc.__cause__
        except OSError as exc:
            raise self._failed(file_error(exc), created) from None
        finally:
            self._join(quiet=True)
            if self.directory is not None:
                self.directory.unlock()
        try:
            self._observe(hook, "gaframe_run_finished", result=result)
            if self.tracking:  # after the observers: the pictures they draw (archive.png) go along
                self.tracking.finish(self.view, result, self.directory.path if self.directory is not None else None)
        except PluginError as exc:
            raise self._files_complete(exc) from exc.__cause__
        return result

    def _files_complete(self, exc: PluginError) -> PluginError:
        """A tracker's error after the run's files are written: it says so."""
        return exc.named("", f"; the run's files in {self.directory.path if self.directory else '(memory)'} "
                             f"are complete")

    def wait_for_trackers(self) -> None:
        """Until what the trackers send in the background is stored (``Tracking.wait``); a refusal then is
        a one-line error that says the run's files are complete, as one in ``finish`` is."""
        try:
            self.tracking.wait()
        except PluginError as exc:
            raise self._files_complete(exc) from exc.__cause__

    def _after_generation(self, hook: Any) -> Callable[[GenerationStats], bool]:
        """What follows each generation: the checkpoint, the progress line, the observers, the caller's
        stop rule; True stops the run."""
        observed = hook.gaframe_generation_done
        search = self.search
        tracking = self.tracking if self.tracking else None
        probe = [self.task.path == "batch"]  # the batch path never calls the run's perception and codec

        def after(stats: GenerationStats) -> bool:
            if probe[0]:
                probe[0] = False
                self._probe(stats.generation)
            if self.recorder is not None:
                self.recorder.take(search.snapshot(), search.history, at_most_every=CHECKPOINT_SECONDS)
            if tracking:
                tracking.log(stats, search.last_fitness)
            if self.progress:
                self.progress(stats)
            stopped = False
            if observed.get_hookimpls():  # no observer installed: no hook call a generation
                stopped = any(bool(r) for r in self._observe(hook, "gaframe_generation_done", stats=stats))
            if self.on_generation is not None and self.on_generation(stats):
                stopped = True
            return stopped

        return after

    def _probe(self, generation: int) -> None:
        """The generation's best table plays the first steps of a reference episode: a perception or codec
        bug stops the run now, not when the elitist is replayed at the end."""
        search = self.search
        if search.best_genome is None:
            return
        try:
            self.task.probe(search.best_genome, search.best_seed)
        except PluginError as exc:
            raise exc.at(generation=generation).named(
                "", "; found by the reference episode a run on the batch path plays after its first generation, "
                    "the first call of its perception and codec") from exc.__cause__

    def _observe(self, hook: Any, name: str, **kwargs: Any) -> list[Any]:
        """Call an observer hook; an observer's exception is reported as that observer's, in one line."""
        try:
            return getattr(hook, name)(run=self.view, **kwargs)
        except GaframeError:
            raise
        except Exception as exc:  # noqa: BLE001
            raise raised("observer", exc, f" in {name}").named(f"an observer ({name})") from exc

    def _flush(self, quiet: bool = False) -> None:
        if self.recorder is not None:
            self.recorder.flush(quiet=quiet)

    def _join(self, quiet: bool = False) -> None:
        if self.recorder is not None:
            self.recorder.join(quiet=quiet)

    def _failed(self, exc: GaframeError, created: bool) -> GaframeError:
        """A component broke the contract, or a file could not be written, mid-run: leave nothing, or an
        intact checkpoint and the way on."""
        fix = "fix the plugin" if isinstance(exc, PluginError) else "fix that"
        tail = ""
        checkpointed = self.recorder.checkpointed if self.recorder is not None else None
        if self.directory is not None and checkpointed is None and created:
            shutil.rmtree(self.directory.path, ignore_errors=True)
            self.directory, self.recorder = None, None
            tail = "; no run directory was kept"
        elif self.directory is not None and checkpointed is None:
            tail = (f"; {self.directory.path} holds no checkpoint yet: {fix}, then gaframe resume "
                    f"{self.directory.path} starts it afresh")
        elif self.directory is not None:
            tail = (f"; the checkpoint of generation {checkpointed} in {self.directory.path} is intact: "
                    f"{fix}, then: gaframe resume {self.directory.path}")
        return extended(exc, tail)

    # -- the end ------------------------------------------------------------------------------
    def _held_out(self) -> dict[str, Any]:
        """The elitist on the held-out scenarios: played once for a deterministic game, else the mean over
        ``validation`` held-out seeds (at least one)."""
        test = self.test_task
        if test is None:
            return {}
        genome = self.best_genome[None, :]
        # played as training plays them (the batch path where the game has one: a held-out score over 100
        # seeds took ~40 s one recorded reference episode at a time), not drawn, so not recorded
        if test.deterministic:
            per = test.scenario_scores(genome, self.best_seed)[:, 0].tolist()  # type: ignore[arg-type]
        else:
            seeds = [validation_seed(self.config.seed, i) for i in range(max(1, self.config.validation))]
            per = np.mean([test.scenario_scores(genome, s)[:, 0] for s in seeds], axis=0).tolist()
        combined = float(np.mean(per) if test.aggregate == "mean" else np.min(per))
        return {"test_fitness": combined, "test_scenario_fitness": [float(v) for v in per],
                "test_scenarios": [test.scenario_name(i) for i in range(test.scenarios)]}

    def _finish(self) -> RunResult:
        """Replay the elitist, re-score it on held-out seeds where that means something, write the files."""
        assert self.best_genome is not None
        episodes = self.task.play(self.best_genome, self.best_seed)
        validation = None
        count = 0 if self.deterministic else self.config.validation
        if count:
            genome = self.best_genome[None, :]
            validation = float(np.mean([self.task.evaluate(genome, validation_seed(self.config.seed, i))[0]
                                        for i in range(count)]))
        self.episodes = episodes
        self.result = RunResult(
            best_fitness=self.best_fitness,
            solved=self.generation_solved is not None,
            generation_solved=self.generation_solved,
            generations=self.generation,
            evaluations=self.evaluations,
            seed=self.config.seed,  # type: ignore[arg-type]
            wall_seconds=round(self.elapsed, 3),
            versions=self.versions(),
            directory=str(self.directory.path) if self.directory is not None else "",
            elitist_seed=self.best_seed,
            scenario_fitness=(self.task.scenario_scores(self.best_genome[None, :], self.best_seed)[:, 0].tolist()
                              if self.task.exact else self.task.scenario_fitness(episodes)),
            validation_fitness=validation,
            validation_evaluations=count,
            deterministic=self.deterministic,
            evaluation_path=self.task.path,
            round=self.round,
            round_starts=list(self.round_starts),
            solved_on="exact" if self.task.exact else "training" if self.deterministic else "held-out",
            confirmation_evaluations=self.search.confirmations,
            **self._held_out(),
        )
        self.elitist = describe_elitist(self.task, self.best_genome, self.best_fitness, episodes)
        if self.directory is not None:
            self._write_final()
        return self.result

    def _write_final(self) -> None:
        assert self.recorder is not None and self.result is not None
        episodes = self.episodes[::self.task.episodes_per_scenario]  # the first episode of each scenario
        self.recorder.write_final(lambda path: self.task.draw(episodes, path, self.best_genome, self.best_seed),
                                 self.elitist, self.result)

    def save(self, path: str | Path) -> RunDirectory:
        """Write the run directory ``gaframe run`` would have written (an in-memory run's, to ``path``)."""
        if self.best_genome is None:
            raise GaframeError("the run has no generation yet: nothing to save")
        self._attach(RunDirectory.create(path, self.config.to_toml()))
        assert self.recorder is not None and self.directory is not None
        self.recorder.take(self.search.snapshot(), self.history)
        if self.result is not None:
            self.result.directory = str(self.directory.path)
            self._write_final()
        return self.directory

    # -- resume (runtime/resume.py) -----------------------------------------------------------
    @classmethod
    def resume(cls, path: str | Path, generations: int | None = None, *,
               progress: Callable[[GenerationStats], None] | None = None, registry: Registry | None = None) -> Run:
        """The run of a run directory, ready to go on: see :func:`gaframe.runtime.resume.resume`."""
        return resuming.resume(cls, path, generations, progress=progress, registry=registry)

    @classmethod
    def load(cls, path: str | Path, generations: int | None = None, *,
             progress: Callable[[GenerationStats], None] | None = None,
             on_generation: Callable[[GenerationStats], Any] | None = None, registry: Registry | None = None) -> Run:
        """A run directory's run, in the state of its checkpoint: see :func:`gaframe.runtime.resume.load`."""
        return resuming.load(cls, path, generations, progress=progress, on_generation=on_generation, registry=registry)

    @property
    def finished(self) -> bool:
        """Whether the run's files are all written (a kill after the last checkpoint leaves them to write)."""
        return self.directory is not None and (self.directory.path / "result.json").exists() and \
            (self.directory.path / "elitist.json").exists()
