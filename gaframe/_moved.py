"""The 0.2 module paths, kept for one release: ``from gaframe.run import Run`` still works and warns.

0.3 layered the kernel (``contract/``, ``runtime/``, ``tools/``; ``docs/design.md``). Each old module
is served by :class:`MovedModules` as a module of its own whose attributes are looked up where
they live now, with a :class:`~gaframe.contract.errors.GaframeDeprecationWarning` that names the
new place, at the line that asked. No file is kept at the old paths, so the folder shows only
the layers. ``gaframe.contract`` (a module in 0.2, the contract's package now) forwards its old
names from its ``__init__``.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import importlib.util
import sys
import warnings
from types import ModuleType
from typing import Any

_SEEDS = ("generation_seed", "seed_sequence_states", "validation_seed", "engine_rng", "episode_seed",
          "_generation_seeds", "_uint32_words")
_EVALUATORS = ("SerialEvaluator", "ProcessEvaluator", "free_cores", "default_evaluator", "generation_seconds",
               "die_with_parent", "POOL_GENERATION_SECONDS", "_init_worker", "_evaluate_chunk", "_worker_task")

#: old module -> (where its names live now, and the names that went elsewhere)
MOVED: dict[str, tuple[str, dict[str, str]]] = {
    "gaframe.errors": ("gaframe.contract.errors", {}),
    "gaframe.hookspecs": ("gaframe.contract.hookspecs", {}),
    "gaframe.specs": ("gaframe.contract.specs", {}),
    "gaframe.protocols": ("gaframe.contract.protocols", {}),
    "gaframe.table": ("gaframe.contract.table", {}),
    "gaframe.gamedata": ("gaframe.contract.gamedata", {}),
    "gaframe.rollout": ("gaframe.runtime.rollout", {"Episode": "gaframe.contract.episodes",
                                                    "Episodes": "gaframe.contract.episodes"}),
    "gaframe.registry": ("gaframe.runtime.registry", {}),
    "gaframe.builtin": ("gaframe.runtime.builtin", {}),
    "gaframe.config": ("gaframe.runtime.config", {}),
    "gaframe.store": ("gaframe.runtime.directory", {}),
    "gaframe.evaluation": ("gaframe.runtime.problem", {**{n: "gaframe.runtime.evaluators" for n in _EVALUATORS},
                                                       "episode_seed": "gaframe.runtime.seeds"}),
    "gaframe.run": ("gaframe.runtime.run", {
        **{n: "gaframe.contract.observed" for n in ("GenerationStats", "RunResult", "RunView")},
        **{n: "gaframe.runtime.seeds" for n in _SEEDS},
        **{n: "gaframe.runtime.elitist" for n in ("load_elitist_bits", "describe_elitist", "FULL_TABLE_ENTRIES",
                                                  "_reported")},
        **{n: "gaframe.runtime.cache" for n in ("FitnessCache", "Found")},
        **{n: "gaframe.runtime.recorder" for n in ("CHECKPOINT_FORMAT", "CHECKPOINT_SECONDS", "UNPLAYED",
                                                   "played_config", "BackgroundWrite")},
        **{n: "gaframe.runtime.compose" for n in ("check_pairing", "create_engine", "trusted_engine")},
        "mean_std": "gaframe.runtime.loop",
    }),
    "gaframe.replay": ("gaframe.tools.replay", {}),
    "gaframe.explain": ("gaframe.tools.explain", {}),
    "gaframe.slim": ("gaframe.tools.slim", {}),
    "gaframe.sweep": ("gaframe.tools.sweep", {}),
    "gaframe.scaffold": ("gaframe.tools.scaffold", {}),
}

def forwarded(old: str, name: str, home: str) -> Any:
    """``name`` of the 0.2 module ``old``, found in ``home``, with a warning at the caller's line."""
    try:
        value = getattr(importlib.import_module(home), name)
    except AttributeError:
        raise AttributeError(f"module {old!r} has no attribute {name!r}") from None
    public = name in getattr(sys.modules.get("gaframe"), "__all__", ())  # the package, imported before any of these
    where = f"from gaframe import {name}" if public else f"from {home} import {name}"
    from gaframe.contract.errors import GaframeDeprecationWarning

    warnings.warn(f"{old}.{name} is deprecated since gaframe 0.3 and goes in 0.4: {where}",
                  GaframeDeprecationWarning, stacklevel=3)
    return value


class MovedModules(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Serves each module of :data:`MOVED` as a thin module that forwards its names."""

    def find_spec(self, fullname: str, path: Any = None, target: Any = None) -> importlib.machinery.ModuleSpec | None:
        if fullname not in MOVED:
            return None
        return importlib.util.spec_from_loader(fullname, self)

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> ModuleType | None:
        return None

    def exec_module(self, module: ModuleType) -> None:
        old = module.__name__
        home, elsewhere = MOVED[old]
        module.__doc__ = f"Deprecated since gaframe 0.3: moved to {home} (docs/design.md)."

        def __getattr__(name: str) -> Any:
            if name.startswith("__"):
                raise AttributeError(name)
            return forwarded(old, name, elsewhere.get(name, home))

        def __dir__() -> list[str]:  # what the module had, so pluggy finds a moved plugin module's hooks
            return sorted(set(dir(importlib.import_module(home))) | set(elsewhere))

        module.__getattr__ = __getattr__  # type: ignore[attr-defined]
        module.__dir__ = __dir__  # type: ignore[attr-defined]


class Package(ModuleType):
    """The ``gaframe`` package's type: importing an old module keeps a name the package exports.

    Python binds a submodule to its parent's attribute when it is first imported, so
    ``from gaframe.rollout import Episodes`` would replace the function ``gaframe.rollout`` with
    the old module of that name (in 0.2 the package's own import came first, and the function
    won). A moved module never replaces an attribute the package already has.
    """

    def __setattr__(self, name: str, value: Any) -> None:
        if (isinstance(value, ModuleType) and f"{self.__name__}.{name}" in MOVED
                and isinstance(getattr(getattr(value, "__spec__", None), "loader", None), MovedModules)
                and name in self.__dict__):
            return
        super().__setattr__(name, value)


def install(package: ModuleType) -> None:
    """Serve the old paths, and keep ``package``'s own names from being replaced by them."""
    if not any(isinstance(finder, MovedModules) for finder in sys.meta_path):
        sys.meta_path.append(MovedModules())
    package.__class__ = Package
