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

import json
import math
from collections.abc import Iterable, Iterator
from typing import IO, Any

from ..recording.bag_files import Bag, BagError, BagMessage, UndecodableError
from ..recording.cdr import CdrError

FORMATS = ('csv', 'ndjson')


def flatten(message: dict[str, Any], prefix: str = '', into: dict[str, Any] | None = None) -> dict[str, Any]:
    """Nested fields as 'a.b' keys; arrays as they are (uint8 arrays as bytes); non-finite scalars as text.

    The columns are added to ``into`` when given (and it is returned).
    """
    out: dict[str, Any] = {} if into is None else into
    for key, value in message.items():
        kind = type(value)
        if kind is dict:
            flatten(value, f'{prefix}{key}.', out)
        elif kind is float and not math.isfinite(value):
            out[prefix + key] = repr(value)  # 'nan', 'inf', '-inf'
        else:
            out[prefix + key] = value  # bytes (uint8 arrays) become JSON arrays when written
    return out


_DIGITS = bytes.maketrans(bytes(range(10)), b'0123456789')
_json = json.JSONEncoder(separators=(',', ':'), default=list).encode  # default: bytes inside arrays of messages


def rows(bag: Bag, messages: Iterable[BagMessage], start_ns: int) -> Iterator[dict[str, Any]]:
    """Flat rows of ``messages``; BagError (one line) at the first that does not decode."""
    for m in messages:
        try:
            decoded = m.schema.decoder(m.data)
        except (CdrError, UndecodableError) as exc:
            raise BagError(f'a message on {m.topic} at {m.log_time} ns does not decode: {exc}') from None
        yield flatten(decoded, '', {'log_time_ns': m.log_time, 'time_s': (m.log_time - start_ns) / 1e9})


def _cell(value: Any) -> str:
    """One CSV field: arrays as JSON, booleans as true/false, floats as their shortest round-trip text.

    Quoted as the csv module quotes (QUOTE_MINIMAL): when it holds a quote, a comma or a line break.
    """
    kind = type(value)
    if kind is str:
        text = value
    elif kind is int or kind is float:
        return str(value)
    elif kind is list:
        text = _json(value)
    elif kind is bytes:
        if value and max(value) < 10:  # genomes, sensor and actuator bits: one digit each
            text = '[' + ','.join(value.translate(_DIGITS).decode('ascii')) + ']'
            return f'"{text}"' if len(value) > 1 else text
        text = _json(list(value))
    elif kind is bool:
        return 'true' if value else 'false'
    else:
        text = _json(value)
    if '"' in text:
        return '"' + text.replace('"', '""') + '"'
    if ',' in text or '\n' in text or '\r' in text:
        return '"' + text + '"'
    return text


def write_rows(rows_: Iterable[dict[str, Any]], fmt: str, out: IO[str]) -> int:
    """Write the rows as CSV (header from the first row) or NDJSON; returns how many."""
    count = 0
    if fmt == 'ndjson':
        for row in rows_:
            out.write(_json(row) + '\n')
            count += 1
        return count
    columns: list[str] | None = None
    for row in rows_:
        if columns is None:
            columns = list(row)
            out.write(','.join(map(_cell, columns)) + '\n')
        elif len(row) != len(columns) or list(row) != columns:
            raise BagError('the messages of this topic do not all have the same fields; use --format ndjson')
        out.write(','.join(map(_cell, row.values())) + '\n')
        count += 1
    return count
