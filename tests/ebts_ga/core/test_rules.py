"""Readable rules reproduce the table on every used row; unused rows are don't-cares."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from ebts_ga.core import COLLECTIVE, HAND, BehaviorTable, readable_rules


def evaluate(expr: str, spec) -> np.ndarray:
    """The expression's value on every row, by Python's own operators on numpy bool arrays (not sympy)."""
    if expr in ('True', 'False'):  # a constant rule (every or no used row)
        return np.full(spec.rows, expr == 'True')
    rows = np.arange(spec.rows)
    bits = {s: ((rows >> (spec.n - 1 - i)) & 1).astype(bool) for i, s in enumerate(spec.sensors.names)}
    return np.asarray(eval(expr, {'__builtins__': {}}, bits))  # & | ~ on bool arrays: and, or, not


@settings(max_examples=15, deadline=None)
@given(st.sampled_from([COLLECTIVE, HAND]), st.integers(0, 2**32 - 1), st.floats(0.0, 0.9))
def test_rules_reproduce_every_used_row(spec, seed, unused_share):
    rng = np.random.default_rng(seed)
    table = BehaviorTable(spec, rng.integers(0, 2, spec.genome_length))
    usage = (rng.random(spec.rows) >= unused_share).astype(int)
    rules = readable_rules(table, usage)
    values = spec.actuators.field_values(table.rows)
    for f in spec.actuators.fields:
        holds = {label: evaluate(expr, spec) for label, expr in rules[f.name].items()}
        for row in np.flatnonzero(usage):
            chosen = [label for label, value in holds.items() if value[row]]
            want = f.label(int(values[f.name][row]))
            if f.bits == 1:
                assert (want == f.label(1)) == bool(chosen)
            else:
                assert want in chosen


def test_unused_rows_shorten_rules():
    # a table whose left wheel is fast exactly when ir_front, except on two rows never visited
    def rule(s):
        return {'left_wheel': 3 if s['ir_front'] else 0, 'right_wheel': 0}

    rows = BehaviorTable.from_function(COLLECTIVE, rule).rows.copy()
    rows[0, :2] = [1, 1]  # row 0 (nothing sensed) also says fast...
    table = BehaviorTable.from_rows(COLLECTIVE, rows)
    assert readable_rules(table)['left_wheel']['fast'] != 'ir_front'
    usage = np.ones(32, dtype=int)
    usage[0] = 0  # ...but row 0 was never used: a don't-care
    assert readable_rules(table, usage)['left_wheel']['fast'] == 'ir_front'
