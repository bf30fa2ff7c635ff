"""One genome codec and one row index / row usage, used by every part of EBTS."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from ebts_ga.core import (
    genome_from_string,
    genome_to_string,
    row_bits,
    row_counts,
    row_indices,
    row_usage,
    validate_genome,
)
from ebts_ga.core.genome import genomes_from_strings, genomes_to_strings


@given(st.lists(st.integers(0, 1), min_size=1, max_size=300))
def test_text_form_round_trips(bits):
    text = genome_to_string(bits)
    assert set(text) <= {'0', '1'} and len(text) == len(bits)
    assert genome_from_string(text).tolist() == bits
    assert genomes_from_strings(genomes_to_strings(np.array([bits, bits[::-1]]))).tolist() == [bits, bits[::-1]]


def test_bad_text_and_bad_arrays_are_named():
    with pytest.raises(ValueError, match="genome character 2 is 'x'"):
        genome_from_string('01x1')
    with pytest.raises(ValueError, match='genome has 3 bits, 4 are needed'):
        genome_from_string('011', 4)
    with pytest.raises(ValueError, match='genome bit 1 is 2'):
        validate_genome([0, 2, 1], 3)


@given(st.integers(1, 6), st.integers(1, 5), st.integers(1, 7), st.integers(0, 2**31))
def test_row_counts_count_each_row_of_each_arena(n, arenas, agents, seed):
    bits = np.random.default_rng(seed).integers(0, 2, (arenas, agents, n))
    rows = row_indices(bits)
    counts = row_counts(rows, 1 << n)
    for a in range(arenas):
        naive = [sum(int(''.join(map(str, b)), 2) == r for b in bits[a]) for r in range(1 << n)]
        assert counts[a].tolist() == naive
    assert row_usage(bits, n).tolist() == counts.sum(axis=0).tolist()


@given(st.integers(1, 12), st.data())
def test_row_bits_invert_the_row_index(n, data):
    row = data.draw(st.integers(0, (1 << n) - 1))
    bits = row_bits(row, n)
    assert len(bits) == n and int(row_indices(np.array(bits))) == row
