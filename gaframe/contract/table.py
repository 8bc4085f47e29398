"""The rule-table layout (n, k, m): how a chromosome of bits is a lookup table.

A genome is a flat array of ``2**n * m * k`` bits (uint8, each 0 or 1). Entry
``s`` (the perception code) occupies bits ``[s*m*k, (s+1)*m*k)``; inside it,
action ``j`` of the series occupies ``[j*k, (j+1)*k)`` and is read most
significant bit first. So with n=5, k=2, m=1 the bits ``1 0`` at offset 2*s
mean: "at perception s, play action code 2".

Every one of the ``2**k`` codes is an action: an ActionCodec names all of them
(a codec with three actions says what its fourth code does), so decoding never
fails and no genome is invalid.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from gaframe.contract.errors import GaframeError

#: A genome longer than this is refused outright (2**30 bits = 128 MiB packed per genome).
MAX_GENOME_BITS = 2**30


def available_memory() -> int:
    """Bytes of physical memory on this machine (a ceiling for a population)."""
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):  # pragma: no cover - non-POSIX
        return 8 * 2**30


@dataclass(frozen=True)
class TableLayout:
    """n perception bits, k bits per action, m actions per entry."""

    n: int
    k: int
    m: int = 1

    def __post_init__(self) -> None:
        for name, value, low in (("n", self.n, 0), ("k", self.k, 1), ("m", self.m, 1)):
            if not isinstance(value, (int, np.integer)) or value < low:
                raise GaframeError(f"table layout: {name} must be an integer >= {low}, got {value!r}")
        if self.n > 40 or self.genome_length > MAX_GENOME_BITS:
            raise GaframeError(
                f"table layout n={self.n}, k={self.k}, m={self.m} needs "
                f"2^{self.n} x {self.m} x {self.k} bits per genome; at most {MAX_GENOME_BITS} "
                f"bits are supported: use fewer perception bits"
            )

    @property
    def entries(self) -> int:
        """Number of table entries, one per perception code: 2**n."""
        return 1 << self.n

    @property
    def entry_bits(self) -> int:
        """Bits per entry: m * k."""
        return self.m * self.k

    @property
    def genome_length(self) -> int:
        """Bits per genome: 2**n * m * k."""
        return self.entries * self.entry_bits

    def check_population_fits(self, population: int) -> None:
        """Refuse, before allocating, a population that cannot fit in memory.

        The engine holds about four (population x genome_length) byte arrays at
        once (parents, children, masks, the cache key); that must fit in half
        of this machine's memory.
        """
        need = 4 * population * self.genome_length
        have = available_memory() // 2
        if need > have:
            raise GaframeError(
                f"a population of {population} genomes of {self.genome_length} bits "
                f"(n={self.n}, k={self.k}, m={self.m}) needs about {need / 2**30:.1f} GiB; "
                f"this machine allows {have / 2**30:.1f} GiB: use a smaller population or fewer bits"
            )

    def decode(self, genomes: np.ndarray) -> np.ndarray:
        """Bits -> action codes: (N, L) or (L,) bits to (N, 2**n, m) or (2**n, m) ints."""
        bits = np.asarray(genomes)
        single = bits.ndim == 1
        if single:
            bits = bits[None, :]
        if bits.shape[-1] != self.genome_length:
            raise GaframeError(
                f"genome has {bits.shape[-1]} bits; layout n={self.n}, k={self.k}, m={self.m} "
                f"needs {self.genome_length}"
            )
        weights = (1 << np.arange(self.k - 1, -1, -1)).astype(np.int64)
        codes = bits.reshape(bits.shape[0], self.entries, self.m, self.k).astype(np.int64) @ weights
        return codes[0] if single else codes

    def encode(self, codes: np.ndarray) -> np.ndarray:
        """Action codes -> bits: the inverse of :meth:`decode`."""
        codes = np.asarray(codes, dtype=np.int64)
        single = codes.ndim == 2
        if single:
            codes = codes[None]
        if codes.shape[1:] != (self.entries, self.m):
            raise GaframeError(f"codes must have shape (..., {self.entries}, {self.m}), got {codes.shape}")
        if codes.min(initial=0) < 0 or codes.max(initial=0) >= (1 << self.k):
            raise GaframeError(f"action codes must lie in [0, {1 << self.k})")
        shifts = np.arange(self.k - 1, -1, -1)
        bits = ((codes[..., None] >> shifts) & 1).astype(np.uint8)
        flat = bits.reshape(codes.shape[0], self.genome_length)
        return flat[0] if single else flat

    def random(self, count: int, rng: np.random.Generator) -> np.ndarray:
        """A uniformly random population of ``count`` genomes."""
        self.check_population_fits(count)
        return rng.integers(0, 2, size=(count, self.genome_length), dtype=np.uint8)

    def to_dict(self) -> dict[str, int]:
        return {"n": self.n, "k": self.k, "m": self.m}


def genome_keys(genomes: np.ndarray) -> list[bytes]:
    """One hashable key per genome (its bits packed), for caching fitness."""
    packed = np.packbits(np.asarray(genomes, dtype=np.uint8), axis=1)
    return [row.tobytes() for row in packed]
