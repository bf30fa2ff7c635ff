"""EBTS's minimiser gives sympy's SOPform text: the same prime implicants, in the same order, the same way written."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ebts_ga.core import COLLECTIVE, HAND, BehaviorTable, readable_rules
from ebts_ga.core.sum_of_products import sum_of_products
from ebts_ga.core.table import row_bits


def sympy_text(names, minterms, dontcares) -> str:
    from sympy import symbols
    from sympy.logic import SOPform

    return str(SOPform(symbols(list(names)), minterms, dontcares))  # a list of names gives a list of symbols


@settings(max_examples=300, deadline=None)
@given(st.integers(1, 7), st.integers(0, 2**32 - 1), st.floats(0.0, 1.0), st.floats(0.0, 0.8))
def test_random_functions_are_written_as_sympy_writes_them(n, seed, true_share, free_share):
    rng = np.random.default_rng(seed)
    # the variables in the table's order, not by name
    names = [
        str(name) for name in rng.permutation(['ir_front', 'photo_left', 'photo_right', 'a', 'touch', 'x2', 'b_1'])[:n]
    ]
    draw = rng.random(2**n)
    free = [row_bits(r, n) for r in range(2**n) if draw[r] < free_share]
    true = [row_bits(r, n) for r in range(2**n) if free_share <= draw[r] < free_share + true_share * (1 - free_share)]
    assert sum_of_products(names, true, free) == sympy_text(names, true, free)


@pytest.mark.parametrize('spec', [COLLECTIVE, HAND])
def test_the_tasks_sensors_on_row_0_and_each_other_row(spec):
    # true on row 0 and one other row, without and with the row after that one as a don't-care (not row 0)
    names = spec.sensors.names
    for row in range(1, spec.rows):
        true = [row_bits(0, spec.n), row_bits(row, spec.n)]
        frees = [[]] + ([[row_bits(row + 1, spec.n)]] if row + 1 < spec.rows else [])
        for free in frees:
            assert sum_of_products(names, true, free) == sympy_text(names, true, free)


def test_no_true_row_is_false_and_a_row_both_true_and_free_is_refused():
    assert sum_of_products(['a', 'b'], [], [[0, 1]]) == 'False'
    with pytest.raises(ValueError, match="both true and a don't-care"):
        sum_of_products(['a', 'b'], [[0, 1]], [[0, 1]])


@pytest.mark.parametrize('spec', [COLLECTIVE, HAND])
def test_a_tables_rules_are_sympys_for_every_field_and_value(spec):
    rng = np.random.default_rng(36)
    for _ in range(4):
        table = BehaviorTable(spec, rng.integers(0, 2, spec.genome_length))
        usage = (rng.random(spec.rows) >= 0.4).astype(int)
        used = usage > 0
        free = [row_bits(int(r), spec.n) for r in np.flatnonzero(~used)]
        values = spec.actuators.field_values(table.rows)
        expected = {}
        for f in spec.actuators.fields:
            expected[f.name] = {}
            for v in [1] if f.bits == 1 else range(2**f.bits):
                true = [row_bits(int(r), spec.n) for r in np.flatnonzero(used & (values[f.name] == v))]
                if true:
                    expected[f.name][f.label(v)] = sympy_text(spec.sensors.names, true, free)
        assert readable_rules(table, usage) == expected
