"""Crossover and mutation over the whole population at once: no per-gene loops.

A crossover takes two (P, L) parent arrays and returns a (P, L) boolean
*swap mask*: where it is True the two children exchange their parents' bits.
So every child bit comes from one parent at the same position by
construction, and the engine applies all masks at once with three xors. A
mutation takes a (P, L) array and returns a mutated copy.

Mutation rate semantics (both are registered; ``bitflip`` is the default):

- ``bitflip``: per bit. Each of the L bits flips independently with
  probability ``rate``; a child has ``rate * L`` flipped bits on average.
- ``entry``: per table entry. Each of the 2**n entries (its m*k bits) is
  replaced by a uniformly random action series with probability ``rate``;
  a redrawn entry may, by chance, equal the old one.
"""

from __future__ import annotations

import numpy as np

from gaframe import GaframeError, TableLayout


class OnePoint:
    """One cut point c in [1, L): the children swap the bits from c on."""

    def __call__(self, a: np.ndarray, b: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        pairs, length = a.shape
        if length < 2:
            return np.zeros(a.shape, dtype=bool)
        return self.mask(pairs, length, rng)

    @staticmethod
    def mask(pairs: int, length: int, rng: np.random.Generator, out: np.ndarray | None = None,
             positions: np.ndarray | None = None) -> np.ndarray:
        """The swap mask for ``pairs`` pairs (``length`` >= 2), written into ``out`` where given
        (the engine's buffer: no new array a generation); ``positions`` is ``np.arange(length)``."""
        cut = rng.integers(1, length, size=pairs)
        return np.greater_equal(np.arange(length) if positions is None else positions, cut[:, None], out=out)


class TwoPoint:
    """Two cut points c1 <= c2: the children swap the bits in [c1, c2)."""

    def __call__(self, a: np.ndarray, b: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        pairs, length = a.shape
        cuts = np.sort(rng.integers(0, length + 1, size=(pairs, 2)), axis=1)
        positions = np.arange(length)
        return (positions >= cuts[:, :1]) & (positions < cuts[:, 1:])


class Uniform:
    """Each bit position swaps between the children with ``swap_probability``."""

    def __init__(self, swap_probability: float = 0.5) -> None:
        if not 0 <= swap_probability <= 1:
            raise GaframeError(f"uniform crossover: swap_probability must be in [0, 1], got {swap_probability}")
        self.swap_probability = swap_probability

    def __call__(self, a: np.ndarray, b: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        return rng.random(a.shape, dtype=np.float32) < self.swap_probability


class BitFlip:
    """Per-bit mutation: every bit flips independently with probability ``rate``.

    At low rates the flipped positions are drawn as the gaps of a Bernoulli
    process (geometric with parameter ``rate``) over the whole population,
    which is exact and draws ``rate * N * L`` numbers instead of ``N * L``.
    """

    def __call__(self, genomes: np.ndarray, rate: float, rng: np.random.Generator,
                 layout: TableLayout | None = None) -> np.ndarray:
        out = np.array(genomes, dtype=np.uint8, copy=True)
        self.flip(out, rate, rng)
        return out

    @staticmethod
    def flip(out: np.ndarray, rate: float, rng: np.random.Generator) -> None:
        """Mutate the uint8 array ``out`` in place (what ``__call__`` does to its copy): the engine
        mutates its children where they are, without a copy and a copy back."""
        if rate <= 0 or out.size == 0:
            return
        if rate >= 0.2:
            np.bitwise_xor(out, (rng.random(out.shape) < rate).view(np.uint8), out=out)
            return
        flat = out.reshape(-1)
        total = flat.size
        expected = total * rate
        scale = -1.0 / np.log1p(-rate)
        # whole-number gaps summed as int64 (exact, several times faster than a float64 cumsum) while
        # they cannot overflow; a rate so low that a gap may not fit sums them as floats
        whole = scale < 2.0 ** 40
        draw = int(expected + 4 * np.sqrt(expected) + 16)  # the gaps drawn at a time (a round)
        last = -1
        while last < total:
            # a round's gaps are drawn and flipped FLIP_BLOCK at a time: the same numbers, in the same order,
            # as one draw of the round (the generator has no state between its values), so the same bits
            # flip, with scratch arrays of one block (100,000 tables of 8192 bits at a rate of 0.05 would need
            # two arrays of 330 MB); a round's gaps past the end are drawn all the same, as before
            for start in range(0, draw, FLIP_BLOCK):
                # geometric gaps by inversion: ceil(Exp(1) / -log(1 - rate)), at least 1; in place, and the
                # previous end added to the first gap before the sum (whole numbers: the same positions)
                positions = rng.standard_exponential(min(FLIP_BLOCK, draw - start))
                if last >= total:  # the round's rest, past the end: drawn, not used
                    continue
                positions *= scale
                np.ceil(positions, out=positions)
                if whole:
                    gaps = positions.astype(np.int64)
                    del positions
                    np.maximum(gaps, 1, out=gaps)
                    gaps[0] += last
                    np.cumsum(gaps, out=gaps)
                    last = int(gaps[-1])
                else:
                    gaps = positions
                    np.maximum(gaps, 1.0, out=gaps)
                    gaps[0] += last
                    np.cumsum(gaps, out=gaps)
                    last = float(gaps[-1])
                flat[gaps[: np.searchsorted(gaps, total)].astype(np.intp, copy=False)] ^= 1


#: The gaps :meth:`BitFlip.flip` draws at a time (16 MB of float64): scratch bounded whatever the population.
FLIP_BLOCK = 1 << 21


class EntryMutation:
    """Per-entry mutation: each table entry is redrawn at random with probability ``rate``."""

    def __call__(self, genomes: np.ndarray, rate: float, rng: np.random.Generator,
                 layout: TableLayout) -> np.ndarray:
        count = genomes.shape[0]
        shaped = genomes.reshape(count, layout.entries, layout.entry_bits)
        redraw = rng.random((count, layout.entries)) < rate
        fresh = rng.integers(0, 2, size=shaped.shape, dtype=genomes.dtype)
        return np.where(redraw[:, :, None], fresh, shaped).reshape(genomes.shape)
