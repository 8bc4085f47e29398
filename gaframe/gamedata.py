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

from gaframe.errors import GaframeError


def read_data_file(spec: str, *, package: str, folder: str, suffix: str, builtin: Sequence[str],
                   what: str, also: Sequence[str] = ()) -> tuple[str, str]:
    """The text of built-in ``package/folder/<spec><suffix>``, or of the file at path ``spec``.

    Returns ``(text, where)``; ``where`` names the file in the parser's error messages.
    ``also`` lists other names the game accepts (``generated``), for the error message.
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
        return path.read_text(encoding="utf-8"), str(path)
    except (OSError, UnicodeDecodeError) as exc:
        raise GaframeError(f"cannot read {what} file {spec!r}: {exc}") from None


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

