"""The exceptions gaframe raises for mistakes: a user's, and a plugin's.

The CLI prints either as a single line and exits with status 2; with
``GAFRAME_TRACEBACK=1`` it prints the traceback too (for plugin authors).
"""

from __future__ import annotations


class GaframeError(Exception):
    """A user's mistake: a bad name, value, file or directory. The message says what is right."""


class PluginError(GaframeError):
    """A component handed the kernel a value that breaks the contract, or raised while playing.

    ``kind`` is the component kind (``"perception"``, ``"selection"``, ...). ``who``
    names the component, its distribution and version once the kernel knows them
    (``perception 'range5' (gaframe-vehicle 0.1.0)``); code that only has the live
    object (``rollout``) raises with ``who`` empty and the kernel fills it in.
    """

    def __init__(self, kind: str, message: str, who: str = "") -> None:
        super().__init__(kind, message, who)
        self.kind, self.message, self.who = kind, message, who

    def __str__(self) -> str:
        return f"{self.who or self.kind}: {self.message}"

    def named(self, who: str, extra: str = "") -> PluginError:
        """The same error, naming its component (and anything the caller adds)."""
        named = PluginError(self.kind, self.message + extra, self.who or who)
        named.__cause__ = self.__cause__
        return named


class GaframeDeprecationWarning(DeprecationWarning):
    """A plugin uses a 0.1 contract that still works but will go; shown once per process."""
