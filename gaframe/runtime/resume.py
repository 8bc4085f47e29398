"""A run continued from its directory: the recorded configuration checked against the checkpoint,
then the search and the recorder restored to it (``Run.resume``, ``Run.load``; ``gaframe resume``).

The functions take the class to build (``Run``), so this module never imports ``run.py``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from gaframe.contract.errors import GaframeError, extended
from gaframe.runtime.cache import FitnessCache
from gaframe.runtime.config import RunConfig
from gaframe.runtime.directory import RunDirectory
from gaframe.runtime.recorder import played_config
from gaframe.runtime.registry import Registry


def resume(cls: Any, path: str | Path, generations: int | None = None, *, progress: Any = None,
           registry: Registry | None = None) -> Any:
    """``Run.resume``: the run of a run directory, ready to go on (afresh from ``config.toml`` if it
    stopped before its first checkpoint); refused when nothing is left to play."""
    directory = RunDirectory.open(path)
    if not (directory.path / "checkpoint.npz").exists() and not (directory.path / "history.csv").exists():
        # stopped before its first checkpoint: start afresh from the recorded configuration
        config = RunConfig.from_mapping(RunConfig.load(directory.config_path), where=str(directory.config_path))
        if generations is not None:
            config = config.replace(generations=generations)
        return cls(config, progress=progress, registry=registry, _directory=directory)
    run = load(cls, path, generations, progress=progress, registry=registry)
    config, directory = run.config, run.directory
    if run.exhausted and run.generation_solved is None and run.finished:
        if config.rounds > 1 or config.stagnation is not None:
            last = run.engine.generation
            how = (f"pass --generations N with N > {last} to lengthen the last round" if last >= config.generations
                   else f"its last round stopped after {last} generations without improvement (stagnation "
                        f"{config.stagnation}); start a new run with --from {path} to go on")
            raise GaframeError(f"{path}: the run already played its {run.round} round(s), {run.generation} "
                               f"generations; {how}")
        raise GaframeError(
            f"{path}: the run already did {run.engine.generation} generations; "
            f"pass --generations N with N > {run.engine.generation} to go on"
        )
    if generations is not None and run.generation_solved is None:
        directory.lock()  # one writer per run directory, from here on
        run.recorder.config_pending = True  # config.toml takes the new limit at the first new checkpoint
    return run


def load(cls: Any, path: str | Path, generations: int | None = None, *, progress: Any = None,
         on_generation: Any = None, registry: Registry | None = None) -> Any:
    """``Run.load``: a run directory's run, in the state of its checkpoint (finished or not); nothing is
    written. The configuration the checkpoint recorded must be the one ``config.toml`` holds now (only
    the generation limit, and the guards against endless episodes, may change)."""
    directory = RunDirectory.open(path)
    config = RunConfig.from_mapping(RunConfig.load(directory.config_path), where=str(directory.config_path))
    arrays, meta = directory.read_checkpoint()
    if generations is not None:
        config = config.replace(generations=generations)
    if config.track:  # a tracker that is not installed here: the run itself does not need it
        from gaframe.runtime.registry import get_registry
        from gaframe.runtime.tracking import check_trackers

        for name, options in config.track.items():
            try:
                check_trackers(config.replace(track={name: options}), registry or get_registry())
            except GaframeError as exc:
                raise extended(exc, f"; to resume without it, remove [track.{name}] from {directory.config_path} "
                                    f"(what the run plays does not depend on it)") from None
    run = cls(config, progress=progress, on_generation=on_generation, registry=registry, _directory=directory)
    engine_state: dict[str, Any] = dict(meta["engine"])
    engine_state.update({k.removeprefix("engine."): v for k, v in arrays.items() if k.startswith("engine.")})
    if "history" not in meta:
        raise GaframeError(f"{path}: the checkpoint was written by an older gaframe and cannot be resumed")
    recorded = meta.get("config")
    if recorded is not None:  # format 2: the checkpoint knows the configuration that made it
        now = played_config(run.config)
        default = played_config(RunConfig(env=run.config.env))  # a key an older gaframe did not record
        for key, value in run.registry.get("environment", run.config.env).spec.former_options.items():
            default.setdefault(f"options.env.{key}", value)  # recorded before the game recorded it
        changed = sorted(k for k in set(now) | set(recorded)
                         if now.get(k) != recorded.get(k, default.get(k)))
        if changed:
            raise GaframeError(f"{directory.config_path}: {', '.join(changed)} changed since the checkpoint was "
                               f"written; a resume must play what the run played (only generations may "
                               f"change, with --generations). Start a new run with --config instead")
    cache = FitnessCache.from_packed(arrays["cache_keys"], arrays["cache_values"], run.layout.genome_length)
    run.search.restore(engine_state, arrays["best_genome"], meta, cache)
    run.seed_from = run.recorder.seed_from = meta.get("seed_from")
    run.recorder.checkpointed = run.generation
    return run
