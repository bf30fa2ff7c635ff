"""Readable rules: each actuator field as a minimised Boolean expression of the sensors.

For every actuator field and each value it takes, the sum-of-products
minimisation (Quine-McCluskey, as sympy's ``SOPform`` does it:
:mod:`.sum_of_products`) of the rows that choose that value, over the sensor
bit names. Rows that were never used (given a row-usage count) are
don't-cares: whatever they hold cannot have mattered, so the minimiser may
use them to shorten the expression.

Notation of the expressions: ``&`` and, ``|`` or, ``~`` not.
"""

from __future__ import annotations

import numpy as np

from .sum_of_products import sum_of_products
from .table import BehaviorTable, row_bits


def readable_rules(table: BehaviorTable, row_usage: np.ndarray | None = None) -> dict[str, dict[str, str]]:
    """``{field: {value label: expression}}`` for each actuator field of ``table``.

    A 1-bit field gets the expression for value 1 only (0 is its complement on
    the used rows). A value no used row chooses is left out. ``True`` means
    every used row chooses the value.
    """
    spec = table.spec
    used = np.ones(spec.rows, dtype=bool) if row_usage is None else np.asarray(row_usage) > 0
    dontcares = [row_bits(int(r), spec.n) for r in np.flatnonzero(~used)]
    values = spec.actuators.field_values(table.rows)
    rules: dict[str, dict[str, str]] = {}
    for f in spec.actuators.fields:
        by_value = {}
        wanted = [1] if f.bits == 1 else range(2**f.bits)
        for v in wanted:
            minterms = [row_bits(int(r), spec.n) for r in np.flatnonzero(used & (values[f.name] == v))]
            if not minterms:
                continue
            by_value[f.label(v)] = sum_of_products(spec.sensors.names, minterms, dontcares)
        rules[f.name] = by_value
    return rules
