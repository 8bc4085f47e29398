"""The training path: ``physics.py`` compiled with numba, ``simulate`` over the whole population."""

from __future__ import annotations

from pathlib import Path

import numba

from gaframe_platformer import physics as P

RULES = ("blocked", "move", "overlaps", "sense", "danger", "sense_ahead", "simulate")


def _compiled_rules() -> dict:
    """physics.py run again in a namespace of its own, its functions compiled there.

    Each rule calls the others by global name; in this namespace those names
    are the compiled versions, so numba compiles the whole chain, while the
    reference game keeps using physics.py as plain Python.
    """
    source = Path(P.__file__).read_text(encoding="utf-8")
    namespace = {"__name__": "gaframe_platformer.physics", "__file__": P.__file__}
    exec(compile(source, P.__file__, "exec"), namespace)
    for name in RULES:
        namespace[name] = numba.njit(cache=True)(namespace[name])
    return namespace


simulate = _compiled_rules()["simulate"]
