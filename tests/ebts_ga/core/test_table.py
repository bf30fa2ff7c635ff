"""Behavior tables: genome <-> table, the row-index convention, the lookups."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ebts_ga.core import COLLECTIVE, HAND, BehaviorTable, BitField, BitLayout, TableSpec, row_indices, row_usage


@st.composite
def specs(draw):
    n = draw(st.integers(1, 7))
    m = draw(st.integers(1, 5))
    return TableSpec('t', BitLayout.of(*[f's{i}' for i in range(n)]), BitLayout.of(*[f'a{i}' for i in range(m)]))


@st.composite
def tables(draw):
    spec = draw(specs())
    bits = draw(st.lists(st.integers(0, 1), min_size=spec.genome_length, max_size=spec.genome_length))
    return BehaviorTable(spec, bits)


def test_paper_genome_lengths():
    assert COLLECTIVE.genome_length == 128 and (COLLECTIVE.n, COLLECTIVE.m) == (5, 4)
    assert HAND.genome_length == 256 and (HAND.n, HAND.m) == (6, 4)


@given(tables())
def test_genome_rows_round_trip(table):
    again = BehaviorTable.from_rows(table.spec, table.rows)
    assert again == table
    assert np.array_equal(again.genome, table.genome)
    text = table.genome_string()
    assert BehaviorTable(table.spec, [int(c) for c in text]) == table


@given(tables(), st.data())
def test_vectorised_lookup_equals_the_per_row_definition(table, data):
    spec = table.spec
    k = data.draw(st.integers(1, 40))
    sensed = np.array(
        data.draw(st.lists(st.lists(st.integers(0, 1), min_size=spec.n, max_size=spec.n), min_size=k, max_size=k)),
        dtype=np.uint8,
    )
    got = table.lookup(sensed)
    for agent in range(k):
        row = sum(int(sensed[agent, i]) << (spec.n - 1 - i) for i in range(spec.n))  # S1 most significant
        want = table.genome[row * spec.m : (row + 1) * spec.m]
        assert np.array_equal(got[agent], want)
        one_row, one_bits = table.lookup_one(list(sensed[agent]))
        assert one_row == row and np.array_equal(one_bits, want)


def test_lookup_handles_agent_and_arena_axes():
    table = BehaviorTable(COLLECTIVE, np.random.default_rng(0).integers(0, 2, 128))
    sensed = np.random.default_rng(1).integers(0, 2, (6, 4, 5))  # arenas x agents x n
    out = table.lookup(sensed)
    assert out.shape == (6, 4, 4)
    assert np.array_equal(out[2, 3], table.lookup(sensed[2, 3][None])[0])


def test_first_sensor_is_most_significant():
    assert row_indices(np.array([1, 0, 0, 0, 0])) == 16
    assert row_indices(np.array([0, 0, 0, 0, 1])) == 1


@pytest.mark.parametrize('bad', [[0, 1], [2] * 128, [0.5] * 128, ['1'] * 128])
def test_bad_genomes_are_rejected(bad):
    with pytest.raises(ValueError):
        BehaviorTable(COLLECTIVE, bad)


def test_lookup_one_rejects_wrong_sensor_vectors():
    table = BehaviorTable(COLLECTIVE, [0] * 128)
    with pytest.raises(ValueError):
        table.lookup_one([0, 1])
    with pytest.raises(ValueError):
        table.lookup_one([0, 1, 2, 0, 0])


@settings(max_examples=50)
@given(st.integers(0, 3), st.integers(0, 3))
def test_multi_bit_fields_encode_and_decode(left, right):
    bits = COLLECTIVE.actuators.encode(left_wheel=left, right_wheel=right)
    values = COLLECTIVE.actuators.field_values(bits)
    assert (int(values['left_wheel']), int(values['right_wheel'])) == (left, right)
    assert list(bits[:2]) == [(left >> 1) & 1, left & 1]  # most significant bit first


def test_hand_sensor_groups_are_named():
    assert HAND.sensors.names == (
        'touch_left_b1',
        'touch_left_b0',
        'touch_center_b1',
        'touch_center_b0',
        'touch_right_b1',
        'touch_right_b0',
    )
    with pytest.raises(ValueError):
        BitField('bad name')
    with pytest.raises(ValueError):
        BitLayout.of('a', 'a')


def test_from_function_builds_a_braitenberg_table():
    def seek(s):
        return {'left_wheel': 3 if s['photo_right'] else 1, 'right_wheel': 3 if s['photo_left'] else 1}

    table = BehaviorTable.from_function(COLLECTIVE, seek)
    _, bits = table.lookup_one([0, 0, 0, 1, 0])  # light on the left -> right wheel fast
    assert list(bits) == [0, 1, 1, 1]


def test_row_usage_counts_visits():
    visits = np.array([[0, 0, 0, 0, 1], [0, 0, 0, 0, 1], [1, 1, 1, 1, 1]])
    usage = row_usage(visits, 5)
    assert usage.shape == (32,) and usage[1] == 2 and usage[31] == 1 and usage.sum() == 3
