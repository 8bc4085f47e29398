"""What games read from their options: data files named or by path, and lists of scenarios.

A game ships built-in data files (courses, maps, levels) inside its package
and also reads a user's file by path; ``read_data_file`` does both with one
error message shape. ``scenario_names`` splits ``"oval,pillars"`` into the
scenarios of one evaluation; ``one_scenario`` is what a game built for one of them reads.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path
from typing import Sequence

from gaframe.contract.errors import GaframeError

#: The largest data file a game reads (a course, level or map of the paper's size is a few KB);
#: a larger one is refused before it is read, let alone parsed or simulated.
MAX_DATA_BYTES = 1 << 20


def read_data_file(spec: str, *, package: str, folder: str, suffix: str, builtin: Sequence[str],
                   what: str, also: Sequence[str] = (), max_bytes: int = MAX_DATA_BYTES) -> tuple[str, str]:
    """The text of built-in ``package/folder/<spec><suffix>``, or of the file at path ``spec``.

    Returns ``(text, where)``; ``where`` names the file in the parser's error messages.
    ``also`` lists other names the game accepts (``generated``), for the error message.
    A file over ``max_bytes`` is refused unread.
    """
    if spec in builtin:
        text = resources.files(package).joinpath(folder, f"{spec}{suffix}").read_text(encoding="utf-8")
        return text, f"{spec}{suffix}"
    path = Path(spec)
    if not path.is_file():
        names = ", ".join([*builtin, *(repr(a) for a in also)])
        raise GaframeError(f"unknown {what} {spec!r}: built-in {what}s are {names}, "
                           f"or give the path of a {suffix} file")
    try:
        size = path.stat().st_size
        if size > max_bytes:
            raise GaframeError(f"{what} file {spec!r} is {size:,} bytes; a {what} file may hold at most "
                               f"{max_bytes:,}")
        return path.read_text(encoding="utf-8"), str(path)
    except UnicodeDecodeError as exc:
        raise GaframeError(f"cannot read {what} file {spec!r}: not UTF-8 text ({exc.reason} at byte "
                           f"{exc.start})") from None
    except OSError as exc:
        raise GaframeError(f"cannot read {what} file {spec!r}: {exc.strerror or exc}") from None


def numbered_lines(text: str) -> list[tuple[int, str]]:
    """``(line number, line)`` as an editor numbers them: split at ``\n`` only (``\r\n`` too).

    ``str.splitlines`` also splits at form feeds, ``\x1c``-``\x1e``, ``\x85`` and the Unicode
    line and paragraph separators, so a parser using it reports wrong line numbers after one.
    """
    return [(n, line.removesuffix("\r")) for n, line in enumerate(text.split("\n"), 1)]


def check_count(count: int, limit: int, what: str, where: str) -> None:
    """One line when a data file holds more of something than a game can simulate in good time."""
    if count > limit:
        raise GaframeError(f"{where}: {count:,} {what}; at most {limit:,} are allowed")


def scenario_names(value: object, what: str) -> list[str]:
    """``"oval, pillars"`` -> ``["oval", "pillars"]``; at least one name."""
    names = [n.strip() for n in str(value).split(",") if n.strip()]
    if not names:
        raise GaframeError(f"{what} must name at least one, e.g. {what}=NAME or {what}=A,B")
    return names


def one_scenario(value: object, option: str, game: str) -> str:
    """The one scenario a game is built for (``"oval"``); a list of several is the kernel's to split.

    A game whose spec names ``scenario_option`` is built once per scenario, so its
    factory sees one name; a list reaching it directly (``VehicleEnv(course="a,b")``) is
    refused with the way that works.
    """
    names = scenario_names(value, option)
    if len(names) != 1:
        raise GaframeError(f"{game}: {option} {str(value)!r} names {len(names)} {option}s; one game plays one. The "
                           f"kernel splits scenarios and builds one game per {option}: --set {option}=A,B "
                           f"(or options {{'env': {{'{option}': 'A,B'}}}} of a gaframe.Problem)")
    return names[0]

