"""Perception codes from a Gymnasium observation space, action codes for its action space.

``gym-auto`` flattens the observation space into dimensions, gives each dimension some
bits and concatenates them, the first dimension in the most significant bits:

- ``Discrete(N)``: the index (``obs - start``) in ceil(log2 N) bits;
- ``MultiBinary(n)``: one bit per element; ``MultiDiscrete``: each element as a Discrete;
- ``Box``: each dimension cut into ``2**bits`` bins: equal width between its bounds
  (``bins="width"``; with ``bits=1`` that is one threshold, the middle) or at the
  quantiles of observations from random play (``bins="quantile"``; ``bits=1``: the
  median). Bounds come from the space where finite, from random play where not (its 1st
  and 99th percentiles), or from the user (``bounds=[[low, high], ...]``). A value out of
  the bounds falls in the first or last bin, so every observation has a valid code;
- ``Tuple`` and ``Dict`` (in the space's key order): their parts, concatenated.

``gym-actions`` encodes ``Discrete(K)`` in ceil(log2 K) bits (a spare code plays action
``code % K`` and is named so), ``MultiBinary(k)`` in k bits, one per element, ``MultiDiscrete``
as one Discrete field per dimension (the first dimension in the most significant bits) and a
bounded ``Box`` as one field per dimension holding the index of one of ``bins`` values evenly
spaced from its low to its high bound (``--set codec.bins=5``, or a list, one per dimension;
Pendulum's torque with bins=5 plays -2, -1, 0, 1, 2). A field's spare codes play index
``code % count``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from gaframe import GaframeError

from gaframe_gymnasium.known import ACTIONS, DIMENSIONS, FIELDS, MINIGRID_ACTIONS, discrete_state_words

#: Perception codes of more bits than this are refused: a table of 2**20 entries is already huge.
MAX_BITS = 20
#: A Box bound this large is treated as no bound (Gymnasium spaces often use float32's max).
UNBOUNDED = 1e10
SUPPORTED_OBSERVATIONS = "Discrete, MultiBinary, MultiDiscrete, Box, and Tuple or Dict of these"
SUPPORTED_ACTIONS = ("Discrete(K) (ceil(log2 K) bits), MultiBinary(k) (k bits, k <= 16), MultiDiscrete (each "
                     "dimension as a Discrete) and a bounded Box (each dimension's bins= values), 16 bits at most")


def _bits_for(values: int) -> int:
    return max(0, math.ceil(math.log2(values))) if values > 1 else 0


def _fmt(x: float) -> str:
    return f"{x:.3g}"


@dataclass
class Dimension:
    """One scalar of the flattened observation and how it becomes bits."""

    name: str
    kind: str                      # "index" (Discrete, binary) or "bins" (Box)
    bits: int
    start: int = 0                 # index: the first value
    size: int = 2                  # index: how many values occur
    low: float = 0.0               # bins: the bounds used
    high: float = 0.0
    source: str = ""               # bins: where the bounds came from: space, user, random play
    edges: np.ndarray = field(default_factory=lambda: np.zeros(0))
    words: Any = None              # index: value -> words, for a known grid world


@dataclass
class Leaf:
    """A part of the observation space that gives scalars: its path and its space."""

    path: tuple[Any, ...]
    space: Any
    label: str


def _leaves(space: Any, path: tuple[Any, ...], label: str, env_name: str, skip: tuple[str, ...]) -> list[Leaf]:
    from gymnasium import spaces

    if isinstance(space, spaces.Tuple):
        return [leaf for i, sub in enumerate(space.spaces)
                for leaf in _leaves(sub, path + (i,), f"{label}[{i}]" if label else str(i), env_name, skip)]
    if isinstance(space, spaces.Dict):
        return [leaf for key, sub in space.spaces.items() if key not in skip
                for leaf in _leaves(sub, path + (key,), f"{label}.{key}" if label else str(key), env_name, skip)]
    if isinstance(space, (spaces.Discrete, spaces.MultiBinary, spaces.MultiDiscrete, spaces.Box)):
        return [Leaf(path, space, label)]
    where = f" at {label!r}" if label else ""
    hint = " (leave a Dict key out with --set perception.skip=[\"KEY\"])" if path else ""
    raise GaframeError(f"perception 'gym-auto' cannot encode {space} in the observation space of {env_name}"
                       f"{where}; it encodes {SUPPORTED_OBSERVATIONS}{hint}")


def _dict_keys(space: Any) -> set[str]:
    """Every key of every Dict in the space (nested in Tuples and Dicts): what ``skip`` may name."""
    from gymnasium import spaces

    if isinstance(space, spaces.Tuple):
        return set().union(*(_dict_keys(sub) for sub in space.spaces))
    if isinstance(space, spaces.Dict):
        return set(space.spaces).union(*(_dict_keys(sub) for sub in space.spaces.values()))
    return set()


def _flat(leaf: Leaf, observation: Any) -> np.ndarray:
    for key in leaf.path:
        observation = observation[key]
    return np.asarray(observation, dtype=np.float64).reshape(-1)


class GymAuto:
    """The observation space's own perception (see the module's docstring for the encoding).

    ``bits`` is the bits per Box dimension (an int, default 1, or one int per Box dimension,
    0 to ignore one); ``bins`` is ``width`` or ``quantile``; ``bounds`` is ``auto`` (the
    default; the
    space's where finite, else random play's), ``estimate`` (random play's for every
    dimension) or a list of ``[low, high]``, one per Box dimension; ``samples`` is how many
    steps of random play estimate bounds and quantiles (seeded, so every process gets the
    same); ``skip`` names Dict keys to leave out. ``describe(code)`` gives the bounds used.
    """

    def __init__(self, env: Any, bits: int | list[int] | None = None, bins: str = "width", bounds: Any = None,
                 samples: int = 2000, skip: list[str] | tuple[str, ...] = ()) -> None:
        # None (the default) is 1 bit and "auto": a default of None lets the kernel pass a list through
        bits = 1 if bits is None else bits
        bounds = "auto" if bounds is None else bounds
        if bins not in ("width", "quantile"):
            raise GaframeError(f"perception 'gym-auto': bins must be 'width' or 'quantile', got {bins!r}")
        if isinstance(samples, bool) or not isinstance(samples, int) or samples < 10:
            raise GaframeError(f"perception 'gym-auto': samples must be an integer >= 10, got {samples!r}")
        if isinstance(skip, str):
            skip = (skip,)
        self.env_name = getattr(env, "id", type(env).__name__)
        family = getattr(env, "family", "")
        space = env.observation_space
        if not isinstance(skip, (list, tuple)) or not all(isinstance(k, str) for k in skip):
            raise GaframeError(f"perception 'gym-auto': skip must be a list of Dict keys, e.g. "
                               f"skip=[\"mission\"], got {skip!r}")
        keys = _dict_keys(space)
        unknown = [k for k in skip if k not in keys]
        if unknown:  # a key left out that is not there leaves nothing out: the user meant another
            has = f"its Dict keys are {', '.join(sorted(keys))}" if keys else "it has no Dict"
            raise GaframeError(f"perception 'gym-auto': skip names {', '.join(map(repr, unknown))}, which the "
                               f"observation space of {self.env_name} does not hold ({has})")
        leaves = _leaves(space, (), "", self.env_name, tuple(skip))
        self.leaves = leaves
        box_dims = sum(int(np.prod(leaf.space.shape)) for leaf in leaves if _is_box(leaf.space))
        per_box = self._box_bits(bits, box_dims)
        user_bounds = self._user_bounds(bounds, box_dims)
        names = self._names(leaves, family)
        dims: list[Dimension] = []
        b = 0
        for leaf in leaves:
            s = leaf.space
            from gymnasium import spaces

            if isinstance(s, spaces.Discrete):
                words = (lambda v, u=getattr(env, "unwrapped", None): discrete_state_words(family, u, v))
                dims.append(Dimension(names.pop(0), "index", _bits_for(int(s.n)), int(s.start), int(s.n),
                                      words=words if family else None))
            elif isinstance(s, spaces.MultiBinary):
                for _ in range(int(np.prod(s.shape))):
                    dims.append(Dimension(names.pop(0), "index", 1, 0, 2))
            elif isinstance(s, spaces.MultiDiscrete):
                for n, start in zip(np.asarray(s.nvec).ravel(), np.asarray(s.start).ravel()):
                    dims.append(Dimension(names.pop(0), "index", _bits_for(int(n)), int(start), int(n)))
            else:
                low, high = np.asarray(s.low, dtype=np.float64).ravel(), np.asarray(s.high, dtype=np.float64).ravel()
                for j in range(len(low)):
                    dim = Dimension(names.pop(0), "bins", per_box[b], low=low[j], high=high[j], source="space")
                    if user_bounds is not None:
                        dim.low, dim.high, dim.source = float(user_bounds[b][0]), float(user_bounds[b][1]), "user"
                    dims.append(dim)
                    b += 1
        self.dims = dims
        boxes = [d for d in dims if d.kind == "bins"]
        needs_play = bins == "quantile" or bounds == "estimate" or any(
            not (abs(d.low) < UNBOUNDED and abs(d.high) < UNBOUNDED) for d in boxes if d.source == "space")
        samples_array = None
        if boxes and needs_play:
            samples_array = self._box_samples(env, samples)
        i = 0
        for d in dims:
            if d.kind != "bins":
                continue
            column = samples_array[:, i] if samples_array is not None else None
            i += 1
            if bounds == "estimate" or (d.source == "space" and not (abs(d.low) < UNBOUNDED and abs(d.high) < UNBOUNDED)):
                d.low, d.high = (float(np.percentile(column, 1)), float(np.percentile(column, 99)))
                d.source = f"random play, {samples} steps"
            count = 1 << d.bits
            if bins == "quantile":
                d.edges = np.quantile(column, np.arange(1, count) / count).astype(np.float64)
                d.source = f"quantiles of random play, {samples} steps"
            else:
                d.edges = d.low + (d.high - d.low) * np.arange(1, count) / count
        self.bins = bins
        flat = [d.name for d in dims if d.kind == "bins" and d.bits and d.source.startswith("random play")
                and not d.low < d.high]
        if flat:  # its bits would double the table for nothing, and its bounds cannot be recorded
            import warnings

            warnings.warn(f"perception 'gym-auto': {', '.join(flat)} of {self.env_name} stayed at one value in "
                          f"{samples} steps of random play, so its bins tell nothing apart; give it 0 bits "
                          f"(perception.bits) or bounds of its own (perception.bounds)", stacklevel=2)
        self.n = sum(d.bits for d in dims)
        if self.n > MAX_BITS:
            raise GaframeError(f"perception 'gym-auto': the observation space of {self.env_name} ({space}) needs "
                               f"{self.n} bits, a table of 2^{self.n} entries; at most {MAX_BITS} bits: set "
                               f"perception.bits lower (or 0 for dimensions to ignore)")
        offsets, shift = [], self.n
        for d in dims:
            shift -= d.bits
            offsets.append(shift)
        self.offsets = offsets
        self._weights = np.array([1 << o for o in offsets], dtype=np.int64)
        self._index = np.array([d.kind == "index" for d in dims])
        self._any_index = bool(self._index.any())
        self._start = np.array([d.start for d in dims], dtype=np.float64)
        self._top = np.array([max(d.size - 1, 0) for d in dims], dtype=np.float64)
        width = max([len(d.edges) for d in dims if d.kind == "bins"], default=0)
        self._edges = np.full((len(dims), max(width, 1)), np.inf)
        for j, d in enumerate(dims):
            if d.kind == "bins":
                self._edges[j, :len(d.edges)] = d.edges
        self.vectorizable = len(leaves) == 1 and _is_box(leaves[0].space)
        # one Discrete space (the grid worlds): the index itself, without numpy per step
        one = dims[0] if len(dims) == 1 and dims[0].kind == "index" and not leaves[0].path else None
        self._discrete = (one.start, one.size) if one is not None and len(leaves) == 1 else None

    # -- building ----------------------------------------------------------------------------
    @staticmethod
    def _box_bits(bits: Any, count: int) -> list[int]:
        values = list(bits) if isinstance(bits, (list, tuple)) else [bits] * count
        if len(values) != count or any(isinstance(v, bool) or not isinstance(v, int) or not 0 <= v <= 8
                                       for v in values):
            raise GaframeError(f"perception 'gym-auto': bits must be an integer in [0, 8] or a list of {count} "
                               f"of them (one per Box dimension), got {bits!r}")
        return values

    @staticmethod
    def _user_bounds(bounds: Any, count: int) -> list[tuple[float, float]] | None:
        if bounds in ("auto", "estimate"):
            return None
        try:
            pairs = [(float(lo), float(hi)) for lo, hi in bounds]
        except (TypeError, ValueError):
            pairs = []
        if len(pairs) != count or any(not lo < hi or not math.isfinite(lo) or not math.isfinite(hi)
                                      for lo, hi in pairs):
            raise GaframeError(f"perception 'gym-auto': bounds must be 'auto', 'estimate' or a list of {count} "
                               f"finite [low, high] pairs with low < high, one per Box dimension, got {bounds!r}")
        return pairs

    @staticmethod
    def _names(leaves: list[Leaf], family: str) -> list[str]:
        names: list[str] = []
        known_fields = FIELDS.get(family, ())
        for i, leaf in enumerate(leaves):
            size = int(np.prod(leaf.space.shape)) if leaf.space.shape else 1
            if len(leaves) == 1 and not leaf.path:
                known = DIMENSIONS.get(family, ())
                if len(known) == size:
                    names.extend(known)
                elif size == 1:
                    names.append("state" if not _is_box(leaf.space) else "x0")
                else:
                    names.extend(f"x{j}" for j in range(size))
                continue
            label = known_fields[i] if len(known_fields) == len(leaves) else leaf.label
            names.extend([label] if size == 1 else [f"{label}[{j}]" for j in range(size)])
        return names

    def _box_samples(self, env: Any, steps: int) -> np.ndarray:
        observations = env.random_observations(steps)
        rows = [np.concatenate([_flat(leaf, o) for leaf in self.leaves if _is_box(leaf.space)]) for o in observations]
        return np.array(rows, dtype=np.float64)

    # -- the perception ----------------------------------------------------------------------
    def flatten(self, observation: Any) -> np.ndarray:
        if len(self.leaves) == 1 and not self.leaves[0].path:
            return np.asarray(observation, dtype=np.float64).reshape(-1)
        return np.concatenate([_flat(leaf, observation) for leaf in self.leaves])

    def bins_of(self, values: np.ndarray) -> np.ndarray:
        """(..., dims) flattened observations -> (..., dims) bin or index per dimension."""
        counted = (values[..., None] >= self._edges).sum(axis=-1)
        if not self._any_index:
            return counted
        index = np.clip(np.nan_to_num(values - self._start, nan=0.0), 0, self._top)
        return np.where(self._index, index, counted).astype(np.int64)

    def __call__(self, observation: Any) -> int:
        if self._discrete is not None:
            start, size = self._discrete
            return min(max(int(observation) - start, 0), size - 1)
        return int(self.bins_of(self.flatten(observation)) @ self._weights)

    def codes(self, observations: np.ndarray) -> np.ndarray:
        """The codes of an (N, dims) array of Box observations at once (the batch path)."""
        return self.bins_of(np.asarray(observations, dtype=np.float64).reshape(len(observations), -1)) @ self._weights

    def describe(self, code: int) -> str:
        parts = []
        for d, offset in zip(self.dims, self.offsets):
            if d.bits == 0:
                continue
            value = (int(code) >> offset) & ((1 << d.bits) - 1)
            if d.kind == "index":
                if value >= d.size:
                    parts.append(f"{d.name} {value} (never perceived: {d.size} values)")
                    continue
                words = d.words(d.start + value) if d.words is not None else None
                parts.append(f"{d.name} {d.start + value}" + (f" ({words})" if words else ""))
                continue
            edges = d.edges
            if value == 0:
                parts.append(f"{d.name} < {_fmt(edges[0])}")
            elif value == len(edges):
                parts.append(f"{d.name} >= {_fmt(edges[-1])}" if len(edges) > 1 else f"{d.name} >= {_fmt(edges[0])}")
            else:
                parts.append(f"{d.name} in [{_fmt(edges[value - 1])}, {_fmt(edges[value])})")
        return ", ".join(parts) if parts else "-"

    def recorded_options(self) -> dict[str, Any]:
        """Bounds it estimated from random play, for config.toml: the run's record says what it saw."""
        boxes = [d for d in self.dims if d.kind == "bins"]
        if not any(d.source.startswith("random play") for d in boxes) or not all(d.low < d.high for d in boxes):
            return {}
        return {"bounds": [[float(d.low), float(d.high)] for d in boxes]}

    def bounds_used(self) -> list[dict[str, Any]]:
        """Every Box dimension's bounds, edges and where they came from (for reports and docs)."""
        return [{"dimension": d.name, "low": float(d.low), "high": float(d.high), "edges": [float(e) for e in d.edges],
                 "source": d.source} for d in self.dims if d.kind == "bins"]


def _is_box(space: Any) -> bool:
    from gymnasium import spaces

    return isinstance(space, spaces.Box)


class GymActions:
    """Action codes for a Discrete, MultiBinary, MultiDiscrete or Box action space (see the module's docstring).

    ``bins`` (Box only): how many values each dimension takes, evenly spaced from its low bound to
    its high bound, both included: one count for every dimension, or a list with one per dimension.
    """

    def __init__(self, env: Any, bins: int | list[int] = 5) -> None:
        from gymnasium import spaces

        space = env.action_space
        name = getattr(env, "id", type(env).__name__)
        family = getattr(env, "family", "")
        self.lookup: np.ndarray | None = None
        if isinstance(space, spaces.Discrete) and space.n >= 1:
            count, start = int(space.n), int(space.start)
            self.k = max(1, _bits_for(count))
            known = ACTIONS.get(family, MINIGRID_ACTIONS if family.startswith("MiniGrid") else ())
            words = list(known) if len(known) == count else [f"action {start + a}" for a in range(count)]
            self.names = tuple(words[c] if c < count else f"{words[c % count]} (code {c} = {c} % {count})"
                               for c in range(1 << self.k))
            self.lookup = np.array([start + c % count for c in range(1 << self.k)], dtype=np.int64)
            self.kind = "discrete"
        elif isinstance(space, spaces.MultiBinary) and 1 <= int(np.prod(space.shape)) <= 16:
            self.k = int(np.prod(space.shape))
            self.shape = tuple(space.shape)
            self.names = tuple(f"bits {c:0{self.k}b}" for c in range(1 << self.k))
            self.kind = "binary"
        elif isinstance(space, spaces.MultiDiscrete):
            nvec = np.asarray(space.nvec, dtype=np.int64).ravel()
            start = np.asarray(getattr(space, "start", np.zeros_like(space.nvec)), dtype=np.int64).ravel()
            self._fields(name, space, [np.arange(s, s + n) for s, n in zip(start.tolist(), nvec.tolist())])
            self.kind = "multi"
        elif isinstance(space, spaces.Box):
            low, high = (np.asarray(b, dtype=np.float64).ravel() for b in (space.low, space.high))
            if not (np.all(np.isfinite(low)) and np.all(np.isfinite(high))) or np.any(np.abs([low, high]) > UNBOUNDED):
                raise GaframeError(f"codec 'gym-actions': the Box action space {space} of {name} has an infinite "
                                   f"bound; the codec plays evenly spaced values between finite bounds")
            counts = self._bins(bins, low.size, name)
            self._fields(name, space, [np.linspace(lo, hi, n) for lo, hi, n in zip(low, high, counts)])
            self.kind = "box"
        else:
            raise GaframeError(f"codec 'gym-actions' cannot encode the action space {space} of {name}; it encodes "
                               f"{SUPPORTED_ACTIONS}")

    @staticmethod
    def _bins(bins: Any, dimensions: int, name: str) -> list[int]:
        counts = list(bins) if isinstance(bins, (list, tuple)) else [bins] * dimensions
        if len(counts) != dimensions or any(isinstance(c, bool) or not isinstance(c, int) or c < 2 for c in counts):
            raise GaframeError(f"codec 'gym-actions': bins must be an integer >= 2, or a list of {dimensions} of "
                               f"them (one per dimension of the action space of {name}), got {bins!r}")
        return counts

    def _fields(self, name: str, space: Any, values: list[np.ndarray]) -> None:
        """One field of bits per dimension, the first dimension in the most significant bits; a field's
        spare codes play value ``index % count``. ``values[d]``: the values dimension d takes."""
        self.shape, self.dtype = tuple(space.shape), space.dtype
        self.values = values
        self.widths = [_bits_for(len(v)) for v in values]
        self.k = max(1, sum(self.widths))
        if self.k > 16:
            raise GaframeError(f"codec 'gym-actions': the action space {space} of {name} needs {self.k} bits a "
                               f"code, more than 16; use fewer bins")
        table = [self._decoded(c) for c in range(1 << self.k)]
        self.table = np.stack(table)
        self.names = tuple("[" + ", ".join(_fmt(x) for x in np.asarray(v).ravel().tolist()) + "]" for v in table)

    def _decoded(self, code: int) -> np.ndarray:
        out, shift = [], sum(self.widths)
        for width, values in zip(self.widths, self.values):
            shift -= width
            out.append(values[((code >> shift) & ((1 << width) - 1)) % len(values)])
        return np.asarray(out, dtype=self.dtype).reshape(self.shape)

    def decode(self, code: int) -> Any:
        if self.kind == "discrete":
            return int(self.lookup[int(code)])
        if self.kind in ("multi", "box"):
            return self.table[int(code)].copy()
        bits = [(int(code) >> (self.k - 1 - i)) & 1 for i in range(self.k)]
        return np.array(bits, dtype=np.int8).reshape(self.shape)
