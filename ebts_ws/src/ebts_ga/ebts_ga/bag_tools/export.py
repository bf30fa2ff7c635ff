"""``bag export``: one topic's messages as flat rows (CSV with a header row, or NDJSON).

Each message is decoded from CDR by rosbags, with its recorded definition,
and flattened: nested fields become ``a.b`` columns; arrays (and byte
arrays) stay one cell, written as JSON in CSV and as JSON arrays in NDJSON.
Two columns come first: ``log_time_ns`` (when the message was recorded) and
``time_s`` (seconds since the bag's first message). Floats keep every digit
(Python's repr); a NaN or infinite field is written ``nan``, ``inf`` or
``-inf`` (in NDJSON as strings); inside an array it is ``NaN``/``Infinity``,
as Python's and JavaScript's JSON readers take it. CSV is quoted as the
csv module quotes it (QUOTE_MINIMAL, newline line ends; see :func:`quoted`).

The columns of a type and how each cell is written are worked out once per
schema, from the type's fields (:func:`_cdr_layout`), so that a row costs
rosbags' decoding and little more; messages of a JSON-encoded topic are
flattened one by one (:func:`flatten`).
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from json.encoder import encode_basestring_ascii
from operator import attrgetter
from typing import IO, Any

from rosbags.interfaces import Nodetype

from ..recording.bag_files import BagError, BagMessage, TopicSchema, UndecodableError
from ..recording.cdr import CdrError, MessageCodec, Types, compiled

FORMATS = ('csv', 'ndjson')
TIME_COLUMNS = ['log_time_ns', 'time_s']

_json = json.JSONEncoder(separators=(',', ':'), default=list).encode  # default: bytes (uint8 arrays) as arrays
Cell = Callable[[Any], Any] | None  # a value as written (None: as it is)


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
            out[prefix + key] = value
    return out


def quoted(text: str) -> str:
    """One CSV field as the csv module writes it (QUOTE_MINIMAL): quoted when it holds a quote, comma or line break.

    Written here, not by csv.writer: on an individual's row (its 8 episodes are
    2.5 kB of JSON full of quotes) ``writerow`` took 110 us against 21 us for
    this (docs/performance.md); tests/bag_tools/test_export_format.py holds it
    to the csv module's output byte for byte.
    """
    if '"' in text:
        return '"' + text.replace('"', '""') + '"'
    if ',' in text or '\n' in text or '\r' in text:
        return '"' + text + '"'
    return text


def _field(value: Any) -> str:
    """A plain value as a CSV field: arrays as JSON, booleans as true/false, numbers as repr writes them."""
    kind = type(value)
    if kind is str:
        return quoted(value)
    if kind is int or kind is float:
        return repr(value)
    if kind is bool:
        return 'true' if value else 'false'
    return quoted(_json(list(value) if kind is bytes else value))


def csv_line(values: Iterable[Any]) -> str:
    """Plain values as one CSV line, without its line end (a header, or a flattened JSON message)."""
    return ','.join(map(_field, values))


def json_line(row: dict[str, Any]) -> str:
    """A row as one NDJSON line, without its line end (uint8 arrays, as bytes, become JSON arrays)."""
    return _json(row)


def _json_float(value: float) -> str:
    if value - value == 0:  # finite
        return repr(value)
    return 'NaN' if value != value else ('Infinity' if value > 0 else '-Infinity')


def _int_list(values: Any) -> str:
    return str(values.tolist()).replace(' ', '')  # numpy integers: their JSON array


_SMALL: list[str] = []  # the text of every uint16: a lookup is twice as fast as str() (made at first use: 15 ms)


def _unsigned_list(values: Any) -> str:
    """An array of unsigned integers as its JSON array (genomes, bits, row usage: the bulk of a run's rows)."""
    if not _SMALL:
        _SMALL.extend(str(i) for i in range(1 << 16))
    try:
        return '[' + ','.join([_SMALL[i] for i in values.tolist()]) + ']'
    except IndexError:  # a value above 65535
        return _int_list(values)


def _integer_list(base: str) -> Callable[[Any], str]:
    return _unsigned_list if base.startswith('uint') or base in ('byte', 'char', 'octet') else _int_list


def _json_list(values: Any) -> str:
    return _json(values.tolist() if hasattr(values, 'tolist') else list(values))


def _bool_text(value: bool) -> str:
    return 'true' if value else 'false'


class _Types:
    """Per-type functions of one codec: a message's fields as JSON text, and its flat columns."""

    def __init__(self, codec: MessageCodec):
        self.codec = codec
        self.types: Types = codec.types
        self._json: dict[str, Callable[[Any], str]] = {}

    def json_of(self, name: str) -> Callable[[Any], str]:
        """Rosbags' object of type ``name`` -> its JSON object text (as json.dumps of its plain data writes it)."""
        if name not in self._json:
            keys, writers = [], []
            for key, (kind, desc) in self.types[name][1]:
                keys.append(key)
                writers.append(self._json_value(kind, desc))
            template = '{' + ','.join(f'{encode_basestring_ascii(k)}:%s' for k in keys) + '}'
            self._json[name] = _templated(template, keys, writers)
        return self._json[name]

    def _json_value(self, kind: Any, desc: Any) -> Callable[[Any], str] | None:
        if kind == Nodetype.NAME:
            return self.json_of(desc)
        if kind == Nodetype.BASE:
            return _JSON_SCALARS.get(desc[0])  # None: an integer, which the template's %s writes
        (inner_kind, inner), _ = desc
        if inner_kind == Nodetype.NAME:
            element = self.json_of(inner)
            return lambda values: '[' + ','.join(map(element, values)) + ']'
        return _json_list if inner[0] in _NOT_INTEGERS else _integer_list(inner[0])


_NOT_INTEGERS = {'float32', 'float64', 'bool', 'string', 'wstring'}
_JSON_SCALARS: dict[str, Callable[[Any], str]] = {
    'bool': _bool_text,
    'float32': _json_float,
    'float64': _json_float,
    'string': encode_basestring_ascii,
    'wstring': encode_basestring_ascii,
}


def _templated(template: str, keys: list[str], writers: list[Callable[[Any], str] | None]) -> Callable[[Any], str]:
    if not keys:
        return lambda _: template
    get = attrgetter(*keys)
    single = len(keys) == 1
    pairs = [(i, w) for i, w in enumerate(writers) if w is not None]

    def write(message: Any) -> str:
        values = [get(message)] if single else list(get(message))
        for i, to_text in pairs:
            values[i] = to_text(values[i])
        return template % tuple(values)

    return write


@dataclass(frozen=True)
class Layout:
    """The columns of a topic's rows and a function from a message's bytes to its cells."""

    columns: list[str]
    cells: Callable[[bytes], list[Any]]


def _columns(types: Types, name: str, prefix: str, out: list[tuple[str, Any, Any]]) -> None:
    """(column, node kind, detail) of each flat column of type ``name``: nested messages become 'a.b' columns."""
    for field, (kind, desc) in types[name][1]:
        if kind == Nodetype.NAME:
            _columns(types, desc, f'{prefix}{field}.', out)
        else:
            out.append((prefix + field, kind, desc))


def _csv_writer(types: _Types, kind: Any, desc: Any) -> Callable[[Any], str]:
    """A column's value -> its CSV field (arrays as JSON)."""
    if kind == Nodetype.BASE:
        base = desc[0]
        if base == 'bool':
            return _bool_text
        return quoted if base in ('string', 'wstring') else repr
    (inner_kind, inner), _ = desc
    if inner_kind == Nodetype.BASE and inner[0] not in _NOT_INTEGERS:
        integers = _integer_list(inner[0])
        return lambda values: '"' + text + '"' if ',' in (text := integers(values)) else text
    to_json = types._json_value(kind, desc)
    assert to_json is not None  # an array's text
    return lambda values: quoted(to_json(values))


def _ndjson_writer(types: _Types, kind: Any, desc: Any) -> Callable[[Any], Any] | None:
    """A column's value -> a value json.dumps writes as documented (None: as it is)."""
    if kind == Nodetype.BASE:
        return (lambda v: v if v - v == 0 else repr(v)) if desc[0] in ('float32', 'float64') else None
    (inner_kind, inner), _ = desc
    if inner_kind == Nodetype.NAME:
        plain = types.codec.plain_of(inner)
        return lambda values: [plain(v) for v in values]
    return list if inner[0] in ('string', 'wstring') else lambda values: values.tolist()


def _cdr_layout(codec: MessageCodec, fmt: str) -> Layout:
    types = _Types(codec)
    fields: list[tuple[str, Any, Any]] = []
    _columns(codec.types, codec.type_name, '', fields)
    names = [column for column, _, _ in fields]
    get = attrgetter(*names) if names else (lambda _: ())
    if fmt == 'csv':
        writers: list[Callable[[Any], Any] | None] = [_csv_writer(types, k, d) for _, k, d in fields]
    else:
        writers = [_ndjson_writer(types, k, d) for _, k, d in fields]
    single = len(names) == 1
    changed = [(i, w) for i, w in enumerate(writers) if w is not None]

    def cells(data: bytes) -> list[Any]:
        values = get(codec.message(data))
        row = [values] if single else list(values)
        for i, write in changed:
            row[i] = write(row[i])
        return row

    return Layout(names, cells)


def _layout(schema: TopicSchema, fmt: str) -> Layout | None:
    """The CDR layout of a schema; None for JSON messages, which are flattened one by one."""
    if schema.message_encoding == 'cdr' and schema.schema_encoding == 'ros2msg':
        try:
            codec = compiled(schema.type_name, schema.schema_data.decode('utf-8'))
        except (CdrError, UnicodeDecodeError) as exc:
            raise BagError(f'the schema of {schema.type_name} does not parse: {exc}') from None
        return _cdr_layout(codec, fmt)
    schema.decoder  # noqa: B018 - UndecodableError for an encoding that cannot be exported
    return None


def export(messages: Iterable[BagMessage], fmt: str, out: IO[str], start_ns: int) -> int:
    """Write ``messages`` as rows (CSV with a header, or NDJSON); returns how many.

    BagError (one line) at the first message that does not decode, or when
    the topic's messages do not all have the same columns.
    """
    csv = fmt == 'csv'
    layouts: dict[int, Layout | None] = {}  # by schema object: every message of a channel shares one
    columns: list[str] = []
    count = 0
    for m in messages:
        key = id(m.schema)
        try:
            fresh = key not in layouts
            if fresh:
                layouts[key] = _layout(m.schema, fmt)
            layout = layouts[key]
            if layout is not None:
                names, cells = layout.columns, layout.cells(m.data)
            else:
                flat = flatten(m.schema.decoder(m.data))
                names, fresh = list(flat), True
                cells = [csv_line(flat.values())] if csv else list(flat.values())
        except (CdrError, UndecodableError) as exc:
            raise BagError(f'a message on {m.topic} at {m.log_time} ns does not decode: {exc}') from None
        if fresh:  # a new schema, or a JSON message: its columns must be the first row's
            if not columns:
                columns = [*TIME_COLUMNS, *names]
                if csv:
                    out.write(csv_line(columns) + '\n')
            elif [*TIME_COLUMNS, *names] != columns:
                raise BagError('the messages of this topic do not all have the same fields; use --format ndjson')
        seconds = (m.log_time - start_ns) / 1e9
        if csv:
            out.write(f'{m.log_time},{seconds!r},' + ','.join(cells) + '\n')
        else:
            out.write(json_line(dict(zip(columns, [m.log_time, seconds, *cells], strict=True))) + '\n')
        count += 1
    return count
