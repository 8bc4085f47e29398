"""``gaframe new-plugin NAME --kind KIND``: a working plugin distribution to start from.

The folder it writes is a complete distribution: ``pyproject.toml`` with the entry point,
the component (a small one that works), a README, and a test that calls
``gaframe.testing.check_plugin``. ``pip install ./gaframe-NAME`` and the component is
there; its test passes as written, so an author changes working code, never starts from
a blank page.
"""

from __future__ import annotations

import re
import textwrap
from pathlib import Path

from gaframe.contract.errors import GaframeError

KINDS = ("game", "selection", "crossover", "mutation", "fitness", "perception")

PYPROJECT = '''\
[build-system]
requires = ["setuptools>=68"]
build-backend = "setuptools.build_meta"

[project]
name = "{dist}"
version = "0.1.0"
description = "A gaframe plugin: {summary}"
requires-python = ">=3.11"
dependencies = ["gaframe>=0.2.0", "numpy>=1.26"{extra_deps}]

[project.optional-dependencies]
test = ["pytest>=8.0", "gaframe-ga>=0.2.0", "gaframe-selection>=0.1.0"]

[project.entry-points.gaframe]
{name_id} = "{package}.plugin"

[tool.setuptools]
packages = ["{package}"]
'''

README = '''\
# {dist}

A gaframe plugin: {summary}.

```sh
pip install -e ".[test]"
gaframe plugins              # lists {kind} '{name}' from {dist}
pytest                       # the conformance kit checks it
{try_it}
```

The component is in `{package}/plugin.py`; the hooks are described in gaframe's
`docs/hooks.md` and the tutorial in `docs/plugins.md`.
'''

GAME = '''\
"""{summary}."""

import numpy as np

import gaframe
from gaframe import ActionCodecSpec, Episodes, EnvironmentSpec, FitnessSpec, PerceptionSpec


@gaframe.hookimpl
def gaframe_environments():
    yield EnvironmentSpec(
        name="{name}", factory="{package}.plugin:Line",
        summary="walk a line to its far end; the start is random (options: length)",
        perception="{name}-position", codec="{name}-moves", fitness="{name}-reached",
        deterministic=False, options={{"length": 8}},
    )


@gaframe.hookimpl
def gaframe_perceptions():
    yield PerceptionSpec(name="{name}-position", factory="{package}.plugin:Position", environments=("{name}",))


@gaframe.hookimpl
def gaframe_action_codecs():
    yield ActionCodecSpec(name="{name}-moves", factory="{package}.plugin:Moves", environments=("{name}",))


@gaframe.hookimpl
def gaframe_fitness_functions():
    yield FitnessSpec(name="{name}-reached", factory="{package}.plugin:Reached", environments=("{name}",))


class Line:
    """Positions 0 .. length-1; reach the last one within 2 * length steps."""

    def __init__(self, length: int = 8):
        if not 2 <= length <= 64:
            raise gaframe.GaframeError(f"{name}: length must be in [2, 64], got {{length!r}}")
        self.length = length

    def reset(self, *, seed=None, options=None):
        self.rng = np.random.default_rng(seed)  # the kernel gives every episode its own seed
        self.x = int(self.rng.integers(0, self.length - 1))
        self.t = 0
        return self.x, {{"x": self.x, "reached": False}}

    def step(self, action):
        self.x = min(max(self.x + action, 0), self.length - 1)
        self.t += 1
        reached = self.x == self.length - 1
        return self.x, float(reached), reached, self.t >= 2 * self.length, {{"x": self.x, "reached": reached}}


class Position:
    n = 6  # codes 0 .. 63: a line of up to 64 positions

    def __call__(self, observation):
        return int(observation)

    def describe(self, code):
        return f"at {{code}}"


class Moves:
    k = 1
    names = ("left", "right")

    def decode(self, code):
        return (-1, 1)[code]


class Reached:
    def __call__(self, episodes: Episodes):
        return np.asarray(episodes.info["reached"], dtype=float)
'''

SELECTION = '''\
"""{summary}."""

import numpy as np

import gaframe
from gaframe import SelectionSpec


@gaframe.hookimpl
def gaframe_selection_schemes():
    yield SelectionSpec(name="{name}", factory="{package}.plugin:BinaryTournament",
                        summary="the fitter of two drawn at random")


class BinaryTournament:
    """(fitness, count, rng) -> count parent indices, for the whole population at once."""

    def __call__(self, fitness, count, rng):
        fitness = np.asarray(fitness, dtype=float)
        pairs = rng.integers(0, len(fitness), size=(count, 2))
        better = fitness[pairs[:, 1]] > fitness[pairs[:, 0]]
        return pairs[np.arange(count), better.astype(np.int64)]
'''

CROSSOVER = '''\
"""{summary}."""

import numpy as np

import gaframe
from gaframe import CrossoverSpec


@gaframe.hookimpl
def gaframe_crossovers():
    yield CrossoverSpec(name="{name}", factory="{package}.plugin:EntrySwap",
                        summary="each table entry from either parent (whole entries, not bits)")


class EntrySwap:
    """(a, b, rng) -> a bool swap mask of the parents' shape; here whole blocks of ``block`` bits."""

    def __init__(self, block: int = 2):
        self.block = block

    def __call__(self, a, b, rng):
        pairs, length = a.shape
        blocks = -(-length // self.block)
        swap = rng.random((pairs, blocks)) < 0.5
        return np.repeat(swap, self.block, axis=1)[:, :length]
'''

MUTATION = '''\
"""{summary}."""

import numpy as np

import gaframe
from gaframe import MutationSpec


@gaframe.hookimpl
def gaframe_mutations():
    yield MutationSpec(name="{name}", factory="{package}.plugin:OneFlip",
                       summary="flip exactly round(rate * L) random bits per genome")


class OneFlip:
    """(genomes, rate, rng, layout) -> a mutated copy; the input is left as it is."""

    def __call__(self, genomes, rate, rng, layout=None):
        out = genomes.copy()
        count, length = out.shape
        flips = int(round(rate * length))
        if flips:
            columns = np.argsort(rng.random((count, length)), axis=1)[:, :flips]
            out[np.arange(count)[:, None], columns] ^= 1
        return out
'''

FITNESS = '''\
"""{summary}."""

import numpy as np

import gaframe
from gaframe import FitnessSpec


@gaframe.hookimpl
def gaframe_fitness_functions():
    yield FitnessSpec(name="{name}", factory="{package}.plugin:Finished",
                      summary="1 for an episode that terminated, else the share of the steps it lasted")


class Finished:
    """Episodes -> one value in [0, 1] per episode: reads the columns every game has."""

    def __call__(self, episodes):
        lasted = episodes.steps / max(int(episodes.steps.max(initial=1)), 1)
        return np.where(episodes.terminated, 1.0, np.clip(lasted, 0.0, 1.0))
'''

PERCEPTION = '''\
"""{summary}."""

import gaframe
from gaframe import PerceptionSpec


@gaframe.hookimpl
def gaframe_perceptions():
    yield PerceptionSpec(name="{name}", factory="{package}.plugin:WallsSeen", environments=("vehicle",),
                         summary="how many of the vehicle's five sensors see a wall (n=3)")


class WallsSeen:
    """The vehicle's five sensor bits -> how many see a wall, 0..5, in 3 bits."""

    n = 3

    def __call__(self, observation):
        return int(sum(observation))

    def describe(self, code):
        return f"{{code}} sensors see a wall"
'''

SOURCES = {"game": GAME, "selection": SELECTION, "crossover": CROSSOVER, "mutation": MUTATION,
           "fitness": FITNESS, "perception": PERCEPTION}
SUMMARIES = {"game": "a game: walk a line to its far end", "selection": "a binary tournament selection",
             "crossover": "a crossover that swaps whole blocks", "mutation": "a mutation that flips a fixed count",
             "fitness": "a fitness any game can use", "perception": "a perception for the vehicle"}
CHECKS = {"game": "environment", "selection": "selection", "crossover": "crossover", "mutation": "mutation",
          "fitness": "fitness", "perception": "perception"}
TRY = {"game": "gaframe run --env {name}", "selection": "gaframe run --env maze --selection {name}",
       "crossover": "gaframe run --env maze --crossover {name}", "mutation": "gaframe run --env maze --mutation {name}",
       "fitness": "gaframe run --env maze --fitness {name}", "perception": "gaframe run --env vehicle --perception {name}"}


def new_plugin(name: str, kind: str, out: Path | None = None) -> Path:
    """Write the distribution ``gaframe-NAME`` for a component of ``kind``; returns its folder."""
    if not re.fullmatch(r"[a-z][a-z0-9-]{0,38}[a-z0-9]", name) or "--" in name:
        raise GaframeError(f"plugin name {name!r}: use 2-40 lowercase letters, digits and single hyphens, "
                           f"starting with a letter (e.g. 'tictactoe' or 'ant-trail')")
    if kind not in KINDS:
        raise GaframeError(f"unknown kind {kind!r}; kinds are {', '.join(KINDS)}")
    dist = f"gaframe-{name}"
    package = dist.replace("-", "_")
    folder = Path(out) if out is not None else Path(dist)
    if folder.exists():
        raise GaframeError(f"{str(folder)!r} already exists; choose another --out")
    fields = {"name": name, "dist": dist, "package": package, "kind": CHECKS[kind], "name_id": package,
              "summary": SUMMARIES[kind], "try_it": TRY[kind].format(name=name),
              "extra_deps": ', "gaframe-vehicle>=0.2.0"' if kind == "perception" else
              (', "gaframe-maze>=0.2.0"' if kind in ("selection", "crossover", "mutation", "fitness") else "")}
    test = textwrap.dedent(f'''\
        """The conformance kit checks the plugin as a run builds it."""

        from gaframe.testing import check_plugin, invoke


        def test_the_{CHECKS[kind]}_conforms():
            check_plugin("{CHECKS[kind]}", "{name}"{', env="maze"' if kind == "fitness" else ''})


        def test_a_run_uses_it(tmp_path):
            args = "{TRY[kind].format(name=name).removeprefix("gaframe ")}".split()
            result = invoke(*args, "--generations", "3", "--population", "20", "--seed", "1",
                            "--evaluator", "serial", "--quiet", "--out", tmp_path / "run")
            assert result.code == 0, result.err
            assert (tmp_path / "run" / "result.json").exists()
        ''')
    try:
        (folder / package).mkdir(parents=True)
        (folder / "tests").mkdir()
    except OSError as exc:
        raise GaframeError(f"cannot create {str(folder)!r}: {exc.strerror}") from None
    (folder / "pyproject.toml").write_text(PYPROJECT.format(**fields), encoding="utf-8")
    (folder / "README.md").write_text(README.format(**fields), encoding="utf-8")
    (folder / package / "__init__.py").write_text(f'"""{fields["summary"]}."""\n', encoding="utf-8")
    (folder / package / "plugin.py").write_text(SOURCES[kind].format(**fields), encoding="utf-8")
    (folder / "tests" / f"test_{package}.py").write_text(test, encoding="utf-8")
    return folder
