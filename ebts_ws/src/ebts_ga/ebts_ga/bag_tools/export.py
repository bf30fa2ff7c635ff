"""``bag export``: one topic's messages as flat rows (CSV with a header row, or NDJSON).

Each message is decoded from CDR with its recorded definition and flattened:
nested fields become ``a.b`` columns; arrays (and byte arrays) stay one cell,
written as JSON in CSV and as JSON arrays in NDJSON. Two columns come first:
``log_time_ns`` (when the message was recorded) and ``time_s`` (seconds since
the bag's first message). Floats keep every digit (Python's repr); a NaN or
infinite field is written ``nan``, ``inf`` or ``-inf`` (in NDJSON as strings);
inside an array it is ``NaN``/``Infinity``, as Python's and JavaScript's JSON
readers take it.
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Callable, Iterable, Iterator
from typing import IO, Any

from ..recording.bag_files import Bag, BagError, BagMessage, UndecodableError, codec_for
from ..recording.cdr import CdrError

FORMATS = ('csv', 'ndjson')


def flatten(message: dict[str, Any], prefix: str = '') -> dict[str, Any]:
    """Nested fields as 'a.b' keys; arrays as they are (uint8 arrays as bytes); non-finite scalars as text."""
    out: dict[str, Any] = {}
    for key, value in message.items():
        name = f'{prefix}{key}'
        kind = type(value)
        if kind is dict:
            out.update(flatten(value, f'{name}.'))
        elif kind is bytes:
            out[name] = value  # a JSON array when written
        elif kind is float and not math.isfinite(value):
            out[name] = repr(value)  # 'nan', 'inf', '-inf'
        else:
            out[name] = value
    return out


_DIGITS = bytes.maketrans(bytes(range(10)), b'0123456789')
_json = json.JSONEncoder(separators=(',', ':'), default=list).encode  # default: bytes inside arrays of messages


def rows(bag: Bag, messages: Iterable[BagMessage], start_ns: int) -> Iterator[dict[str, Any]]:
    """Flat rows of ``messages``; BagError (one line) at the first that does not decode."""
    last: tuple[Any, Callable[[bytes], dict[str, Any]]] | None = None  # (schema object, its decoder)
    for m in messages:
        try:
            if last is None or last[0] is not m.schema:
                last = (m.schema, codec_for(m.schema))
            decoded = last[1](m.data)
        except (CdrError, UndecodableError) as exc:
            raise BagError(f'a message on {m.topic} at {m.log_time} ns does not decode: {exc}') from None
        yield {'log_time_ns': m.log_time, 'time_s': (m.log_time - start_ns) / 1e9, **flatten(decoded)}


def _cell(value: Any) -> Any:
    """A CSV cell: arrays as JSON, booleans as true/false (numbers and text go to the csv module as they are)."""
    if isinstance(value, list):
        return _json(value)
    if isinstance(value, bytes):
        if value and max(value) < 10:  # genomes, sensor and actuator bits: one digit each
            return '[' + ','.join(value.translate(_DIGITS).decode('ascii')) + ']'
        return _json(list(value))
    if isinstance(value, bool):
        return 'true' if value else 'false'
    return value


_PLAIN = frozenset((int, float, str))  # written by the csv module as they are


def write_rows(rows_: Iterable[dict[str, Any]], fmt: str, out: IO[str]) -> int:
    """Write the rows as CSV (header from the first row) or NDJSON; returns how many."""
    count = 0
    if fmt == 'ndjson':
        for row in rows_:
            out.write(_json(row) + '\n')
            count += 1
        return count
    writer = csv.writer(out, lineterminator='\n')
    columns: list[str] | None = None
    for row in rows_:
        if columns is None:
            columns = list(row)
            writer.writerow(columns)
        elif len(row) != len(columns) or list(row) != columns:
            raise BagError('the messages of this topic do not all have the same fields; use --format ndjson')
        writer.writerow([v if type(v) in _PLAIN else _cell(v) for v in row.values()])
        count += 1
    return count
