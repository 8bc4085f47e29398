"""Crossover and mutation: the properties a user relies on, over many random cases."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gaframe import TableLayout
from gaframe.testing import check_crossover, check_mutation, check_plugin
from gaframe_ga.operators import BitFlip, EntryMutation, OnePoint, TwoPoint, Uniform

CROSSOVERS = [OnePoint(), TwoPoint(), Uniform()]


def apply(mask, a, b):
    diff = (a ^ b) & mask.view(np.uint8)
    return a ^ diff, b ^ diff


@settings(max_examples=60, deadline=None)
@given(pairs=st.integers(1, 20), length=st.integers(2, 300), seed=st.integers(0, 2**32 - 1),
       which=st.integers(0, 2))
def test_children_take_each_bit_from_one_parent(pairs, length, seed, which):
    rng = np.random.default_rng(seed)
    a = rng.integers(0, 2, size=(pairs, length), dtype=np.uint8)
    b = rng.integers(0, 2, size=(pairs, length), dtype=np.uint8)
    mask = CROSSOVERS[which](a, b, rng)
    ca, cb = apply(mask, a, b)
    assert mask.shape == a.shape and mask.dtype == bool
    assert np.all((ca == a) | (ca == b)) and np.all((cb == a) | (cb == b))
    assert np.array_equal(ca + cb, a + b)  # what one child takes, the other keeps


@settings(max_examples=40, deadline=None)
@given(length=st.integers(2, 500), seed=st.integers(0, 2**32 - 1))
def test_one_point_swaps_one_tail(length, seed):
    mask = OnePoint()(np.zeros((8, length), np.uint8), np.ones((8, length), np.uint8), np.random.default_rng(seed))
    for row in mask:
        changes = np.flatnonzero(np.diff(row.astype(int)))
        assert len(changes) == 1 and not row[0] and row[-1]


@settings(max_examples=40, deadline=None)
@given(length=st.integers(2, 500), seed=st.integers(0, 2**32 - 1))
def test_two_point_swaps_one_contiguous_block(length, seed):
    mask = TwoPoint()(np.zeros((8, length), np.uint8), np.ones((8, length), np.uint8), np.random.default_rng(seed))
    for row in mask:
        assert len(np.flatnonzero(np.diff(row.astype(int)))) <= 2
        assert not (row[0] and row[-1]) or row.all()


@pytest.mark.parametrize("rate", [0.001, 0.05, 0.3, 0.9])
@pytest.mark.parametrize("length", [64, 8192])
def test_bitflip_flips_rate_times_length_bits_on_average(rate, length):
    genomes = np.zeros((200, length), dtype=np.uint8)
    flipped = BitFlip()(genomes, rate, np.random.default_rng(1))
    n = genomes.size
    expected, sd = n * rate, np.sqrt(n * rate * (1 - rate))
    assert abs(int(flipped.sum()) - expected) < 5 * sd
    per_position = flipped.mean(axis=0)  # no position is favoured
    assert abs(per_position.mean() - rate) < 5 * np.sqrt(rate * (1 - rate) / n)
    assert genomes.sum() == 0  # the input is not touched


def test_bitflip_is_deterministic_and_leaves_rate_zero_alone():
    g = np.random.default_rng(0).integers(0, 2, size=(30, 100), dtype=np.uint8)
    assert np.array_equal(BitFlip()(g, 0.1, np.random.default_rng(5)), BitFlip()(g, 0.1, np.random.default_rng(5)))
    assert np.array_equal(BitFlip()(g, 0.0, np.random.default_rng(5)), g)
    assert np.array_equal(BitFlip()(g, 1.0, np.random.default_rng(5)), 1 - g)


def test_entry_mutation_redraws_whole_entries_at_the_rate():
    layout = TableLayout(n=6, k=2, m=4)  # entries of 8 bits
    genomes = np.zeros((500, layout.genome_length), dtype=np.uint8)
    out = EntryMutation()(genomes, 0.05, np.random.default_rng(2), layout)
    entries = out.reshape(500, layout.entries, layout.entry_bits)
    changed = entries.any(axis=2)
    # a redrawn entry is all-zero again with probability 2**-8
    assert abs(changed.mean() - 0.05 * (1 - 2**-8)) < 0.004


@pytest.mark.parametrize("operator", [OnePoint(), TwoPoint(), Uniform(), Uniform(0.1)])
def test_crossovers_pass_the_conformance_check(operator):
    check_crossover(operator)


@pytest.mark.parametrize("operator", [BitFlip(), EntryMutation()])
def test_mutations_pass_the_conformance_check(operator):
    check_mutation(operator)


@pytest.mark.parametrize("kind, name", [("crossover", "one-point"), ("crossover", "two-point"),
                                        ("crossover", "uniform"), ("mutation", "bitflip"),
                                        ("mutation", "entry")])
def test_registered_operators_pass_the_conformance_check(kind, name):
    check_plugin(kind, name)


def test_conformance_check_catches_a_crossover_that_returns_children():
    def children(a, b, rng):
        return a.copy()

    with pytest.raises(AssertionError, match="bool swap mask"):
        check_crossover(children)


@pytest.mark.parametrize("rate", [1e-13, 0.001, 0.05, 0.19])
@pytest.mark.parametrize("shape", [(1, 3), (7, 64), (40, 1000)])
def test_bitflip_a_block_of_gaps_at_a_time_flips_the_same_bits(monkeypatch, rate, shape):
    """The gaps are drawn and flipped a block at a time (bounded scratch at 100,000 tables): the same bits
    flip, and the random stream after them is the same, whatever the block (one block: the round at once)."""
    import gaframe_ga.operators as module

    def flipped(block):
        monkeypatch.setattr(module, "FLIP_BLOCK", block)
        rng = np.random.default_rng(11)
        out = np.zeros(shape, np.uint8)
        BitFlip.flip(out, rate, rng)
        return out, rng.random()

    whole, after = flipped(1 << 30)
    for block in (1, 2, 5, 64):
        blocked, later = flipped(block)
        assert np.array_equal(blocked, whole) and later == after
    assert rate < 0.01 or whole.size < 100 or whole.any()  # (some bits do flip)
