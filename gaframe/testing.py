"""The conformance kit, for a plugin author's own tests: one line per component, as a run builds it.

Like Gymnasium's ``check_env``: each check raises ``AssertionError`` with a message that says what
the component did wrong, and returns quietly when it conforms::

    from gaframe.testing import check_environment, check_plugin, invoke
    def test_my_game():
        check_environment(MyGame(), MyPerception(), MyCodec())
        check_plugin("environment", "mygame")     # as a run builds it, defaults included
        assert invoke("run", "--env", "mygame", "--generations", "3", "--quiet").code == 0

A front door, like ``gaframe`` itself: the checks live in :mod:`gaframe.tools.kit`; ``invoke``
runs the command line in this process.
"""

from __future__ import annotations

import contextlib
import io
from dataclasses import dataclass
from typing import Any, Iterator

from gaframe.tools.kit import (
    check_batch,
    check_codec,
    check_crossover,
    check_engine,
    check_environment,
    check_evaluator,
    check_fitness,
    check_mutation,
    check_perception,
    check_pictures,
    check_plugin,
    check_same_distribution,
    check_same_episodes,
    check_selection,
)


@dataclass
class CliResult:
    """What a ``gaframe`` command did: exit status, stdout, stderr (unpacks as a tuple)."""

    code: int
    out: str
    err: str

    def __iter__(self) -> Iterator[Any]:
        return iter((self.code, self.out, self.err))


def invoke(*args: Any) -> CliResult:
    """Run ``gaframe ARGS...`` in this process, as the console script would, and capture it."""
    from gaframe.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            main([str(a) for a in args])
            code = 0
        except SystemExit as exc:
            code = int(exc.code or 0)
    return CliResult(code, out.getvalue(), err.getvalue())


__all__ = [
    "CliResult",
    "check_perception",
    "check_codec",
    "check_environment",
    "check_pictures",
    "check_batch",
    "check_same_distribution",
    "check_same_episodes",
    "check_fitness",
    "check_selection",
    "check_crossover",
    "check_mutation",
    "check_engine",
    "check_evaluator",
    "check_plugin",
    "invoke",
]
