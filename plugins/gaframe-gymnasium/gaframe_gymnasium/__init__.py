"""gaframe and Gymnasium, both ways.

- ``gaframe run --env gym --set id=...``: any Gymnasium environment as a gaframe game
  (``bridge.py``, registered by ``plugin.py``).
- ``import gaframe_gymnasium``: gaframe's built-in games become Gymnasium environments,
  ``gymnasium.make("gaframe/Vehicle-v0", course="pillars")``, ``gaframe/Platformer-v0``,
  ``gaframe/Maze-v0`` (``export.py``, docs/gymnasium-export.md).

Registering imports no game and not even Gymnasium: gaframe loads this package with every
plugin, and a run of the vehicle should not pay for importing Gymnasium. If Gymnasium is
imported already, the ids are registered at once; otherwise as soon as it is imported
(in either order, ``gymnasium.make`` finds them). Registering twice changes nothing.
"""

from __future__ import annotations

import importlib.abc
import importlib.util
import sys
from typing import Any

#: gaframe game -> (Gymnasium id, entry point)
GAMES = {
    "vehicle": ("gaframe/Vehicle-v0", "gaframe_gymnasium.export:VehicleEnv"),
    "platformer": ("gaframe/Platformer-v0", "gaframe_gymnasium.export:PlatformerEnv"),
    "maze": ("gaframe/Maze-v0", "gaframe_gymnasium.export:MazeEnv"),
}


def register() -> list[str]:
    """Register every built-in game with Gymnasium (a second call changes nothing); their ids."""
    import gymnasium

    for env_id, entry_point in GAMES.values():
        if env_id not in gymnasium.registry:
            gymnasium.register(id=env_id, entry_point=entry_point)
    return [env_id for env_id, _ in GAMES.values()]


class _RegisterAfterImport(importlib.abc.MetaPathFinder):
    """Registers the games right after ``import gymnasium`` has run, then leaves ``sys.meta_path``."""

    def find_spec(self, name: str, path: Any = None, target: Any = None) -> Any:
        if name != "gymnasium":
            return None
        if self in sys.meta_path:
            sys.meta_path.remove(self)
        spec = importlib.util.find_spec(name)
        if spec is None or spec.loader is None or not hasattr(spec.loader, "exec_module"):
            return spec
        run = spec.loader.exec_module

        def exec_module(module: Any) -> None:
            run(module)
            register()

        spec.loader.exec_module = exec_module  # type: ignore[method-assign]
        return spec


if "gymnasium" in sys.modules:
    register()
elif not any(isinstance(finder, _RegisterAfterImport) for finder in sys.meta_path):
    sys.meta_path.insert(0, _RegisterAfterImport())

__all__ = ["GAMES", "register"]
