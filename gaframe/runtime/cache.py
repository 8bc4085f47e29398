"""A deterministic game's fitness by genome, for one generation: exact lookups in whole arrays."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np


#: Cached rows of this many bytes (as uint8 bits) or more are kept packed: 64 MB, 8,192 tables of 8192 bits.
PACK_BYTES = 64 * 2**20


class Found(NamedTuple):
    """What :meth:`FitnessCache.lookup` found of a generation's genomes."""

    fresh: np.ndarray | range | None  # the genomes to evaluate, first occurrences in order; None: all of them
    hits: list[int]  # genomes found in the cache (all distinct) ...
    rows: list[int]  # ... at these rows of it
    source: np.ndarray | None  # with repeats: per genome a cache row >= 0, or -1 - k for the k-th fresh one
    distinct: np.ndarray | None  # with repeats: the first occurrence of each distinct genome
    sampled: list[int] | None  # the genomes' sampled hashes, where they tell every genome apart ...
    sampled_set: set[int] | None  # ... and their set


class FitnessCache:
    """One generation's fitness by genome, for a deterministic game, held as plain arrays.

    ``rows`` are the genomes ((U, L) uint8 bits, distinct, in the order they first appeared;
    never changed afterwards, so a checkpoint can keep them as they are), ``values`` their
    fitness. Rows of :data:`PACK_BYTES` or more are kept packed, 8 bits to a byte (``packed()``),
    and not the array handed in: the cache of 100,000 tables of 8192 bits holds 100 MB, not the
    population's 800 MB (which the engine may then let go of while it breeds the next one).
    A genome is looked up in two steps, both exact:

    - sampled: a 64-bit hash of 32 of the genome's 8-byte words (256 of its bits, one a byte:
      the first 128 and the last 128, which one-point crossover takes from different parents;
      two runs read cold after the engine's breeding take about a quarter less than the eight
      short runs of before). Where these tell every genome of the generation
      apart, and every cached one, a genome whose sampled hash no cached row has is not
      cached, and one whose hash a row has is cached exactly if it equals that row (compared);
    - otherwise (repeated genomes, genomes alike on the sample, tables under 512 bits or not
      whole words): a hash of all the packed bits, every hit compared row for row, the
      repeats resolved one at a time, and a true collision of full hashes falls back to exact
      ``bytes`` keys for that generation.
    """

    _MULTIPLIERS = np.random.Generator(np.random.PCG64(20261213)).integers(
        1, 2**63, size=1 << 14, dtype=np.uint64) * np.uint64(2) + np.uint64(1)
    SAMPLED_WORDS = 32

    def __init__(self, rows: np.ndarray | None = None, values: np.ndarray | None = None,
                 sampled: list[int] | None = None, sampled_set: set[int] | None = None) -> None:
        """``sampled`` (and ``sampled_set``, its set): the rows' sampled hashes, where the caller has them."""
        rows = np.zeros((0, 0), np.uint8) if rows is None else np.ascontiguousarray(rows, dtype=np.uint8)
        self.values = np.zeros(0, np.float64) if values is None else np.asarray(values, dtype=np.float64)
        if sampled is None and len(rows):
            hashed = self.sampled_hashes(rows)
            sampled = hashed.tolist() if hashed is not None else None
        self._keep(rows)
        self._index(sampled, sampled_set)

    def _index(self, sampled: list[int] | None, sampled_set: set[int] | None = None) -> None:
        """The rows' sampled hashes, kept where they tell every row apart; the full hashes' index unmade."""
        self._sampled: tuple[list[int], set[int]] | None = None
        if sampled is not None:
            keyset = set(sampled) if sampled_set is None else sampled_set
            if len(keyset) == self.shape[0]:  # else two cached genomes alike on the sample
                self._sampled = (sampled, keyset)
        self._full: dict[int, int] | None = None  # the full hashes' index, made when first needed

    @staticmethod
    def _large(count: int, length: int) -> bool:
        """Are ``count`` rows of ``length`` bits kept packed?"""
        return count * length >= PACK_BYTES and length > 0

    def _keep(self, rows: np.ndarray) -> None:
        """Hold ``rows`` (uint8 bits), packed if they are large."""
        self.shape = rows.shape
        if rows.ndim == 2 and self._large(*rows.shape):
            self._bits, self._packed = None, np.packbits(rows, axis=1)
        else:
            self._bits, self._packed = rows, None

    @property
    def rows(self) -> np.ndarray:
        """The cached genomes as uint8 bits (unpacked on each call where they are kept packed)."""
        if self._bits is not None:
            return self._bits
        return np.unpackbits(self._packed, axis=1, count=self.shape[1])

    def _rows(self, index: list[int]) -> np.ndarray:
        """The cached genomes at ``index``, as uint8 bits."""
        if self._bits is not None:
            return self._bits[index]
        return np.unpackbits(self._packed[index], axis=1, count=self.shape[1])

    @classmethod
    def kept(cls, rows: np.ndarray, values: np.ndarray, sampled: list[int], sampled_set: set[int]) -> FitnessCache:
        """The cache of a generation whose genomes' sampled hashes told them all apart: ``rows`` (uint8,
        C-contiguous) and ``values`` (float64) as they are, without the constructor's conversions."""
        cache = object.__new__(cls)
        cache._keep(rows)
        cache.values, cache._sampled, cache._full = values, (sampled, sampled_set), None
        return cache

    @classmethod
    def from_packed(cls, packed: np.ndarray, values: np.ndarray, length: int) -> FitnessCache:
        """The cache a checkpoint holds (packed rows) for genomes of ``length`` bits."""
        packed = np.asarray(packed, dtype=np.uint8)
        if packed.ndim != 2 or packed.shape[1] != (length + 7) // 8 or len(packed) != len(values):
            return cls()
        if not cls._large(len(packed), length):
            return cls(np.unpackbits(packed, axis=1, count=length), values)
        cache = cls(None, values)
        cache.shape, cache._bits, cache._packed = (len(packed), length), None, np.ascontiguousarray(packed)
        hashed = cls.sampled_hashes_packed(cache._packed, length)
        cache._index(hashed.tolist() if hashed is not None else None)
        return cache

    def packed(self) -> np.ndarray:
        """The rows' bits packed, as a checkpoint keeps them."""
        return self._packed if self._packed is not None else np.packbits(self._bits, axis=1)

    @classmethod
    def hashes(cls, packed: np.ndarray) -> np.ndarray:
        width = packed.shape[1]
        if width % 8:
            packed = np.concatenate([packed, np.zeros((len(packed), 8 - width % 8), np.uint8)], axis=1)
        words = np.ascontiguousarray(packed).view(np.uint64)
        multipliers = cls._MULTIPLIERS
        if words.shape[1] > len(multipliers):
            multipliers = np.resize(multipliers, words.shape[1])
        return np.dot(words, multipliers[:words.shape[1]])  # the products' sum modulo 2**64

    @classmethod
    def sampled_hashes(cls, genomes: np.ndarray) -> np.ndarray | None:
        """A hash of SAMPLED_WORDS 8-byte words of each genome, half at each end; None where the
        genomes are short (under 512 bits, where the full hash is as cheap) or not whole words."""
        length = genomes.shape[1]
        if length < 512 or length % 8 or not genomes.flags.c_contiguous:
            return None
        words, half = genomes.view(np.uint64), cls.SAMPLED_WORDS // 2
        sample = np.concatenate((words[:, :half], words[:, length // 8 - half:]), axis=1)  # two slices, no gather
        return sample @ cls._MULTIPLIERS[:cls.SAMPLED_WORDS]

    @classmethod
    def sampled_hashes_packed(cls, packed: np.ndarray, length: int) -> np.ndarray | None:
        """:meth:`sampled_hashes` of genomes of ``length`` bits given packed: the same values, from the
        bytes that hold the sampled bits."""
        if length < 512 or length % 8:
            return None
        half = cls.SAMPLED_WORDS // 2 * 8  # bits at each end
        ends = np.concatenate((packed[:, :half // 8], packed[:, length // 8 - half // 8:]), axis=1)
        sample = np.ascontiguousarray(np.unpackbits(ends, axis=1)).view(np.uint64)
        return sample @ cls._MULTIPLIERS[:cls.SAMPLED_WORDS]

    def lookup(self, genomes: np.ndarray) -> Found | None:
        """Which of this generation's genomes are cached, which to evaluate; None on a full-hash
        collision."""
        same = self.shape[1:] == genomes.shape[1:]
        count = len(genomes)
        hashed = self.sampled_hashes(genomes)
        if hashed is not None and (self._sampled is not None or not same or not self.shape[0]):
            keys = hashed.tolist()
            distinct = set(keys)
            if len(distinct) == count:  # the sample tells them apart: exact by the sample
                known, known_set = self._sampled if same and self._sampled is not None else ([], set())
                common = known_set & distinct
                if len(common) <= 8:
                    hits = sorted((keys.index(k), known.index(k)) for k in common)
                else:
                    here, there = dict(zip(keys, range(count))), dict(zip(known, range(len(known))))
                    hits = sorted((here[k], there[k]) for k in common)
                if len(hits) > 8:
                    index, rows = [i for i, _ in hits], [j for _, j in hits]
                    equal = (self._rows(rows) == genomes[index]).all(axis=1).tolist()
                elif hits:
                    known_rows = self._rows([j for _, j in hits])
                    equal = [known_rows[h].tobytes() == genomes[i].tobytes() for h, (i, _) in enumerate(hits)]
                else:
                    equal = []
                hits = [h for h, e in zip(hits, equal) if e]  # alike on the sample only: fresh
                return self._found(hits, count, keys, distinct)
        return self._lookup_full(np.packbits(genomes, axis=1), same)

    @staticmethod
    def _found(hits: list[tuple[int, int]], count: int, sampled: list[int] | None = None,
               sampled_set: set[int] | None = None) -> Found:
        if not hits:
            return Found(None, [], [], None, None, sampled, sampled_set)
        index, rows = [i for i, _ in hits], [j for _, j in hits]
        if index[-1] == len(index) - 1:  # the first ones (the elitists): the rest in one piece
            fresh = range(len(index), count)  # (a range: indexed like the array, without making one)
        else:
            mask = np.ones(count, bool)
            mask[index] = False
            fresh = np.flatnonzero(mask)
        return Found(fresh, index, rows, None, None, sampled, sampled_set)

    def _lookup_full(self, packed: np.ndarray, same: bool) -> Found | None:
        if not same:
            known: dict[int, int] = {}
        else:
            if self._full is None:
                self._full = dict(zip(self.hashes(self.packed()).tolist(), range(self.shape[0])))
            known = self._full
        keys = self.hashes(packed).tolist()
        count = len(keys)
        distinct = set(keys)
        if len(distinct) < count:  # the same genome twice (or a collision): one at a time
            return self._lookup_repeats(packed, keys, known)
        common = known.keys() & distinct
        hits = sorted((keys.index(k), known[k]) for k in common)
        if hits and not np.array_equal(self.packed()[[j for _, j in hits]], packed[[i for i, _ in hits]]):
            return None
        return self._found(hits, count)

    def _lookup_repeats(self, packed: np.ndarray, keys: list[int], known: dict[int, int]) -> Found | None:
        source = np.empty(len(packed), np.int64)
        fresh: dict[int, int] = {}
        fresh_index: list[int] = []
        first: dict[int, int] = {}
        for i, h in enumerate(keys):
            if h not in first:
                first[h] = i
            j = known.get(h)
            if j is None:
                j = fresh.get(h)
                if j is None:
                    j = fresh[h] = len(fresh_index)
                    fresh_index.append(i)
                j = -1 - j
            source[i] = j
        cached = source >= 0
        reference = np.empty_like(packed)
        if cached.any():
            reference[cached] = self.packed()[source[cached]]
        if not cached.all():
            reference[~cached] = packed[np.asarray(fresh_index, np.int64)[-1 - source[~cached]]]
        if not np.array_equal(reference, packed):
            return None
        return Found(np.asarray(fresh_index, np.int64), [], [], source, np.asarray(list(first.values()), np.int64),
                     None, None)
