"""export's CSV is what the csv module writes (QUOTE_MINIMAL), and its NDJSON is JSON; flat columns as documented."""

from __future__ import annotations

import csv
import io
import json
import math

from hypothesis import given, settings
from hypothesis import strategies as st
from rosbags.highlevel import AnyReader

from ebts_ga.bag_tools.export import csv_line, export, flatten, json_line
from ebts_ga.recording.bag_files import open_bag
from ebts_ga.recording.bag_writer import BagWriter
from ebts_msgs.msg import EpisodeResult, Individual

scalars = st.one_of(
    st.text(alphabet=st.sampled_from('ab ,"\r\n\u00fc'), max_size=12) | st.text(max_size=12),
    st.integers(-(2**63), 2**64),
    st.floats(allow_nan=False, allow_infinity=False),
    st.booleans(),
)
values = st.one_of(scalars, st.lists(st.integers(0, 2**32), max_size=6), st.binary(max_size=8))


def reference_field(value) -> str:
    """What export writes for a plain value, built on json.dumps."""
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, bytes):
        return json.dumps(list(value), separators=(',', ':'))
    if isinstance(value, list):
        return json.dumps(value, separators=(',', ':'))
    return str(value)


def csv_module_text(rows) -> str:
    """Rows as the csv module writes them, each line ended by \\n.

    Written with \\r\\n line ends and cut: with \\n ones csv.writer leaves a
    field with a carriage return unquoted, and its own reader then splits it.
    """
    out = []
    for row in rows:
        line = io.StringIO()
        csv.writer(line, lineterminator='\r\n').writerow(row)
        out.append(line.getvalue()[:-2] + '\n')
    return ''.join(out)


@settings(max_examples=300, deadline=None)
@given(st.lists(st.dictionaries(st.sampled_from('abcdef'), values, min_size=6, max_size=6), min_size=1, max_size=4))
def test_csv_is_byte_identical_to_the_csv_module(rows):
    rows = [{k: r[k] for k in 'abcdef'} for r in rows]  # the same columns in every row
    ours = ''.join(csv_line(line) + '\n' for line in [list('abcdef'), *(r.values() for r in rows)])
    assert ours == csv_module_text([list('abcdef'), *([reference_field(v) for v in r.values()] for r in rows)])


def test_flat_columns_nested_fields_arrays_and_non_finite_floats():
    message = {'header': {'stamp': {'sec': 1, 'nanosec': 2}}, 'bits': b'\x00\x01', 'v': float('nan'), 'e': [{'x': 1.5}]}
    flat = flatten(message)
    assert list(flat) == ['header.stamp.sec', 'header.stamp.nanosec', 'bits', 'v', 'e']
    assert flat['v'] == 'nan'
    assert json.loads(json_line(flat)) == {
        'header.stamp.sec': 1,
        'header.stamp.nanosec': 2,
        'bits': [0, 1],
        'v': 'nan',
        'e': [{'x': 1.5}],
    }


def _reference_plain(value):
    """rosbags' decoded value as plain data, written independently of export's per-type code."""
    if hasattr(value, '__dataclass_fields__'):
        return {k: _reference_plain(getattr(value, k)) for k in value.__dataclass_fields__ if k != '__msgtype__'}
    if hasattr(value, 'tolist'):
        return value.tolist()
    if isinstance(value, list):
        return [_reference_plain(v) for v in value]
    return value


def _reference_cells(message, prefix=''):
    cells = {}
    for key, value in _reference_plain(message).items():
        cells.update(_reference_flat(prefix + key, value))
    return cells


def _reference_flat(key, value):
    if isinstance(value, dict):
        out = {}
        for k, v in value.items():
            out.update(_reference_flat(f'{key}.{k}', v))
        return out
    if isinstance(value, float) and not math.isfinite(value):
        return {key: repr(value)}
    return {key: value}


def test_a_bag_exports_as_the_csv_module_and_json_write_rosbags_decoding(tmp_path):
    """The per-type fast path (templates, hand quoting) against csv.writer and json.dumps of rosbags' objects."""
    awkward = ['plain', 'with, comma', 'with "quotes"', 'line\nbreak', 'cr\rhere', 'ünï', '']
    bag_dir = tmp_path / 'bag'
    writer = BagWriter(bag_dir, 'bag')
    writer.add_topic('/individuals', 'ebts_msgs/msg/Individual')
    for i, text in enumerate(awkward):
        episodes = [
            EpisodeResult(
                episode=e,
                e1=[1.5, math.nan, math.inf, -math.inf, 1e-300, 0.1][(i + e) % 6],
                final_distance=-0.0,
                delivery_frame=-e,
                row_usage=[0, 7, 65535, 65536 + i, 2**32 - 1][: e % 6],
                reused=bool(e % 2),
            )
            for e in range(i % 4)
        ]
        individual = Individual(
            run_id=text,
            generation=i,
            bits=[1, 0, 9, 255][: i % 5],
            fitness=[math.nan, 2.5, math.inf, -1.0][i % 4],
            episodes=episodes,
            row_usage=[3] * i,
            worker_id=text[::-1],
            reused=bool(i % 2),
        )
        writer.write('/individuals', individual, 1_000_000_000 + i * 10_000_000)
    writer.close()
    ours = io.StringIO()
    bag = open_bag(bag_dir)
    assert export(bag.messages(), 'csv', ours, bag.start_ns) == len(awkward)
    want = []
    with AnyReader([bag_dir]) as reader:
        for connection, time_ns, raw in reader.messages():
            cells = _reference_cells(reader.deserialize(raw, connection.msgtype))
            row = {'log_time_ns': time_ns, 'time_s': (time_ns - bag.start_ns) / 1e9, **cells}
            want += [list(row)] if not want else []
            want.append([reference_field(v) for v in row.values()])
    assert list(csv.reader(io.StringIO(ours.getvalue(), newline=''))) == want
    assert ours.getvalue() == csv_module_text(want)
    ndjson = io.StringIO()
    export(open_bag(bag_dir).messages(), 'ndjson', ndjson, bag.start_ns)
    lines = [json.loads(line) for line in ndjson.getvalue().splitlines()]
    assert [line['run_id'] for line in lines] == awkward
    assert [line['bits'] for line in lines] == [[1, 0, 9, 255][: i % 5] for i in range(len(awkward))]
    assert lines[0]['fitness'] == 'nan' and lines[2]['fitness'] == 'inf'
