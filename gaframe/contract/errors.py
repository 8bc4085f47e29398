"""The exceptions gaframe raises for mistakes: a user's, and a plugin's.

The CLI prints either as a single line and exits with status 2; with
``GAFRAME_TRACEBACK=1`` it prints the traceback too (for plugin authors).
"""

from __future__ import annotations

import warnings


class GaframeError(Exception):
    """A user's mistake: a bad name, value, file or directory. The message says what is right."""


class PluginError(GaframeError):
    """A component handed the kernel a value that breaks the contract, or raised while playing.

    ``kind`` is the component kind (``"perception"``, ``"selection"``, ...). ``who``
    names the component, its distribution and version once the kernel knows them
    (``perception 'range5' (gaframe-vehicle 0.1.0)``); code that only has the live
    object (``rollout``) raises with ``who`` empty and the kernel fills it in.
    """

    def __init__(self, kind: str, message: str, who: str = "", where: dict | None = None, tail: str = "") -> None:
        super().__init__(kind, message, who, where, tail)
        self.kind, self.message, self.who = kind, message, who
        #: where in an evaluation it happened: ``genome`` (index in the population),
        #: ``generation``, ``scenario`` (its name) and ``seed`` (the episode's reset seed), as far as known
        self.where = dict(where or {})
        #: what the caller added: the state of the run directory, a hint
        self.tail = tail

    def __str__(self) -> str:
        place = self.place()
        return f"{self.who or self.kind}: {self.message}{f' ({place})' if place else ''}{self.tail}"

    def named(self, who: str, extra: str = "") -> PluginError:
        """The same error, naming its component (and anything the caller adds)."""
        named = PluginError(self.kind, self.message, self.who or who, self.where, self.tail + extra)
        named.__cause__ = self.__cause__
        return named

    def at(self, **where: object) -> PluginError:
        """The same error, knowing more of where it happened (keys already known stay)."""
        located = PluginError(self.kind, self.message, self.who, {**where, **self.where}, self.tail)
        located.__cause__ = self.__cause__
        return located

    def place(self) -> str:
        """``genome 17, scenario 'oval', episode seed 123``: where to look, for a message."""
        parts = []
        if "genome" in self.where:
            parts.append(f"genome {self.where['genome']}")
        if "generation" in self.where:
            parts.append(f"generation {self.where['generation']}")
        if "scenario" in self.where:
            parts.append(f"scenario {self.where['scenario']!r}")
        if "seed" in self.where:
            parts.append(f"episode seed {self.where['seed']}")
        return ", ".join(parts)


def extended(exc: GaframeError, tail: str) -> GaframeError:
    """The same error with ``tail`` added to its line (what became of the run or sweep, the way on); a
    PluginError keeps its kind, component and place."""
    if isinstance(exc, PluginError):
        return exc.named("", tail)
    return GaframeError(f"{exc}{tail}")


class GaframeDeprecationWarning(DeprecationWarning):
    """A 0.1 contract, or a 0.2 import path, that still works but will go; shown once per process."""


_shown: set[str] = set()


def say_once(message: str, category: type[Warning] = UserWarning) -> None:
    """A warning said once per process, however often the code that says it runs."""
    if message not in _shown:
        _shown.add(message)
        warnings.warn(message, category, stacklevel=3)


def deprecated(message: str) -> None:
    """A 0.1 contract still in use: said once per process, then it keeps working."""
    say_once(message, GaframeDeprecationWarning)


warnings.filterwarnings("default", category=GaframeDeprecationWarning)
