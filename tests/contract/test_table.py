import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gaframe import GaframeError, TableLayout


def test_genome_length_is_entries_times_series_times_bits():
    layout = TableLayout(n=5, k=2, m=1)
    assert (layout.entries, layout.entry_bits, layout.genome_length) == (32, 2, 64)
    assert TableLayout(n=4, k=2, m=4).genome_length == 16 * 8


def test_bit_order_is_entry_major_and_msb_first():
    layout = TableLayout(n=2, k=2, m=2)
    bits = np.zeros(layout.genome_length, dtype=np.uint8)
    # entry 1, second action of its series: bits 1*4 + 1*2 = 6, 7 -> "10" = code 2
    bits[6] = 1
    codes = layout.decode(bits)
    assert codes.shape == (4, 2)
    assert codes[1, 1] == 2 and codes.sum() == 2


@settings(max_examples=50, deadline=None)
@given(n=st.integers(0, 6), k=st.integers(1, 4), m=st.integers(1, 4), seed=st.integers(0, 2**32 - 1))
def test_encode_inverts_decode(n, k, m, seed):
    layout = TableLayout(n=n, k=k, m=m)
    genomes = layout.random(3, np.random.default_rng(seed))
    codes = layout.decode(genomes)
    assert codes.min() >= 0 and codes.max() < 2**k
    assert np.array_equal(layout.encode(codes), genomes)


def test_a_layout_too_large_is_refused_before_allocating():
    with pytest.raises(GaframeError, match="bits per genome"):
        TableLayout(n=36, k=2, m=1)
    layout = TableLayout(n=24, k=8, m=4)  # 2**24 * 32 bits per genome: fine alone
    with pytest.raises(GaframeError, match="GiB"):
        layout.check_population_fits(100_000)


def test_decode_refuses_a_genome_of_the_wrong_length():
    with pytest.raises(GaframeError, match="needs 64"):
        TableLayout(5, 2, 1).decode(np.zeros(63, dtype=np.uint8))
