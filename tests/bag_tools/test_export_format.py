"""export's CSV is what the csv module writes (QUOTE_MINIMAL), and its NDJSON is JSON; flat columns as documented."""

from __future__ import annotations

import csv
import io
import json

from hypothesis import given, settings
from hypothesis import strategies as st

from ebts_ga.bag_tools.export import flatten, write_rows

scalars = st.one_of(
    st.text(max_size=12), st.integers(-(2**63), 2**64), st.floats(allow_nan=False, allow_infinity=False), st.booleans()
)
values = st.one_of(scalars, st.lists(st.integers(0, 2**32), max_size=6), st.binary(max_size=8))


def reference_field(value) -> str:
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, bytes):
        return json.dumps(list(value), separators=(',', ':'))
    if isinstance(value, list):
        return json.dumps(value, separators=(',', ':'))
    return str(value)


@settings(max_examples=300, deadline=None)
@given(st.lists(st.dictionaries(st.sampled_from('abcdef'), values, min_size=6, max_size=6), min_size=1, max_size=4))
def test_csv_is_byte_identical_to_the_csv_module(rows):
    rows = [{k: r[k] for k in 'abcdef'} for r in rows]  # the same columns in every row
    ours = io.StringIO()
    write_rows(rows, 'csv', ours)
    theirs = io.StringIO()
    writer = csv.writer(theirs, lineterminator='\n')
    writer.writerow(list('abcdef'))
    for r in rows:
        writer.writerow([reference_field(v) for v in r.values()])
    assert ours.getvalue() == theirs.getvalue()


def test_flat_columns_nested_fields_arrays_and_non_finite_floats():
    message = {'header': {'stamp': {'sec': 1, 'nanosec': 2}}, 'bits': b'\x00\x01', 'v': float('nan'), 'e': [{'x': 1.5}]}
    flat = flatten(message)
    assert list(flat) == ['header.stamp.sec', 'header.stamp.nanosec', 'bits', 'v', 'e']
    assert flat['v'] == 'nan'
    out = io.StringIO()
    write_rows([flat], 'ndjson', out)
    assert json.loads(out.getvalue()) == {
        'header.stamp.sec': 1,
        'header.stamp.nanosec': 2,
        'bits': [0, 1],
        'v': 'nan',
        'e': [{'x': 1.5}],
    }
