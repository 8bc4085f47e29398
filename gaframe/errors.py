"""The one exception type a user's mistake raises.

The CLI prints its message as a single line and exits with status 2.
"""


class GaframeError(Exception):
    """A user's mistake: a bad name, value, file or directory. The message says what is right."""
