"""Behavior table files: JSON (lossless, loadable), CSV and Markdown truth tables.

JSON layout (``format: ebts-table``, ``format_version: 1``)::

    {"format": "ebts-table", "format_version": 1,
     "task": "collective",
     "sensors": ["ir_front", ...],          # bit names, table order (n)
     "actuators": ["left_b1", ...],         # bit names, table order (m)
     "sensor_fields": [{"name": "ir_front", "bits": 1}, ...],
     "actuator_fields": [{"name": "left", "bits": 2, "labels": [...]}, ...],
     "genome": "0110...",                   # 2^n * m characters, rows in index order
     "fitness": 512.3,                      # or null
     "provenance": {"run_id": ..., "generation": ..., "seed": ..., "ebts_version": ...},
     "readings": {"direction_frame": "finger"},  # the task model's readings it was evolved under
     "row_usage": [12, 0, ...]}             # optional: visits per row

Every problem with a file raises :class:`TableFileError`, whose message names
the file and what is wrong with it.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .atomic_write import write_atomic
from .genome import genome_from_string
from .spec import BitField, BitLayout, TableSpec
from .table import BehaviorTable, row_bits

FORMAT = 'ebts-table'
FORMAT_VERSION = 1


class TableFileError(ValueError):
    """A table file is missing, malformed, or does not fit the expected table."""


@dataclass
class TableRecord:
    """A behavior table with what is known about it."""

    table: BehaviorTable
    fitness: float | None = None
    provenance: dict[str, Any] = field(default_factory=dict)
    row_usage: np.ndarray | None = None
    # the structural readings of the task model it was evolved under (TaskParams.readings);
    # None: not recorded (a file from before readings, evolved under their first values)
    readings: dict[str, Any] | None = None

    @property
    def spec(self) -> TableSpec:
        """The table's spec."""
        return self.table.spec

    def to_dict(self) -> dict[str, Any]:
        """The JSON document of this record."""
        spec = self.spec
        doc: dict[str, Any] = {
            'format': FORMAT,
            'format_version': FORMAT_VERSION,
            'task': spec.task,
            'sensors': list(spec.sensors.names),
            'actuators': list(spec.actuators.names),
            'sensor_fields': spec.sensors.to_list(),
            'actuator_fields': spec.actuators.to_list(),
            'genome': self.table.genome_string(),
            'fitness': (None if self.fitness is None or not math.isfinite(self.fitness) else float(self.fitness)),
            'provenance': dict(self.provenance),
        }
        if self.readings is not None:
            doc['readings'] = dict(self.readings)
        if self.row_usage is not None:
            doc['row_usage'] = [int(x) for x in self.row_usage]
        return doc


def save_table(path: str | os.PathLike[str], record: TableRecord) -> Path:
    """Write ``record`` as JSON (atomically and durably: a reader never sees half a file)."""
    return write_atomic(path, json.dumps(record.to_dict(), indent=2) + '\n', durable=True)


def _fail(source: str, problem: str) -> TableFileError:
    return TableFileError(f'{source}: {problem}')


def _layout(doc: dict[str, Any], key: str, source: str) -> BitLayout:
    names = doc.get(key)
    if not isinstance(names, list) or not names or not all(isinstance(n, str) for n in names):
        raise _fail(source, f'"{key}" must be a non-empty list of names')
    fields_key = key[:-1] + '_fields'
    try:
        if fields_key in doc:
            if not isinstance(doc[fields_key], list):
                raise ValueError(f'"{fields_key}" must be a list')
            layout = BitLayout.from_list(doc[fields_key])
        else:
            layout = BitLayout(tuple(BitField(n) for n in names))
    except (ValueError, KeyError, TypeError) as exc:
        raise _fail(source, f'bad "{fields_key}": {exc}') from None
    if list(layout.names) != names:
        raise _fail(source, f'"{key}" {names} do not match "{fields_key}" {list(layout.names)}')
    return layout


def table_from_dict(doc: Any, source: str = '<table>', expect: TableSpec | None = None) -> TableRecord:
    """Validate a parsed table document and build its record."""
    if not isinstance(doc, dict):
        raise _fail(source, 'a table file holds a JSON object')
    if doc.get('format', FORMAT) != FORMAT:
        raise _fail(source, f'format is {doc.get("format")!r}, not {FORMAT!r}')
    if doc.get('format_version', FORMAT_VERSION) != FORMAT_VERSION:
        raise _fail(source, f'format_version {doc.get("format_version")!r} is not supported')
    missing = [k for k in ('task', 'sensors', 'actuators', 'genome') if k not in doc]
    if missing:
        raise _fail(source, f'missing {", ".join(missing)}')
    if not isinstance(doc['task'], str) or not doc['task']:
        raise _fail(source, '"task" must be a non-empty string')
    spec = TableSpec(doc['task'], _layout(doc, 'sensors', source), _layout(doc, 'actuators', source))
    if spec.n > 16:
        raise _fail(source, f'{spec.n} sensor bits: at most 16 are supported')
    genome = doc['genome']
    if not isinstance(genome, str):
        raise _fail(source, '"genome" must be a string of 0 and 1')
    try:
        bits = genome_from_string(genome)
    except ValueError as exc:
        raise _fail(source, str(exc)) from None
    if len(genome) != spec.genome_length:
        raise _fail(
            source,
            f'genome has {len(genome)} bits; {spec.n} sensors and '
            f'{spec.m} actuators need 2^{spec.n} * {spec.m} = {spec.genome_length}',
        )
    if expect is not None and spec != expect:
        raise _fail(
            source,
            f'table is for task {spec.task!r} with sensors {list(spec.sensors.names)} '
            f'and actuators {list(spec.actuators.names)}; expected task '
            f'{expect.task!r} with sensors {list(expect.sensors.names)} and '
            f'actuators {list(expect.actuators.names)}',
        )
    fitness = doc.get('fitness')
    if fitness is not None and (isinstance(fitness, bool) or not isinstance(fitness, (int, float))):
        raise _fail(source, '"fitness" must be a number or null')
    provenance = doc.get('provenance', {})
    if not isinstance(provenance, dict):
        raise _fail(source, '"provenance" must be an object')
    readings = doc.get('readings')
    if readings is not None and (
        not isinstance(readings, dict) or not all(isinstance(v, (str, bool, int, float)) for v in readings.values())
    ):
        raise _fail(source, '"readings" must be an object of names and plain values')
    usage = doc.get('row_usage')
    if usage is not None:
        if (
            not isinstance(usage, list)
            or len(usage) != spec.rows
            or not all(isinstance(u, int) and not isinstance(u, bool) and u >= 0 for u in usage)
        ):
            raise _fail(source, f'"row_usage" must list {spec.rows} non-negative counts')
        usage = np.asarray(usage, dtype=np.int64)
    table = BehaviorTable(spec, bits)
    return TableRecord(table, None if fitness is None else float(fitness), provenance, usage, readings)


def load_table(path: str | os.PathLike[str], expect: TableSpec | None = None) -> TableRecord:
    """Load and validate a JSON table file; ``expect`` also checks it fits that spec."""
    source = str(path)
    try:
        text = Path(path).read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise _fail(source, f'cannot read: {exc.strerror if isinstance(exc, OSError) else exc}') from None
    try:
        doc = json.loads(text)
    except RecursionError:
        raise _fail(source, 'not a table file: JSON nested too deeply') from None
    except json.JSONDecodeError as exc:
        what = (
            'empty file'
            if not text.strip()
            else f'not valid JSON ({exc.msg} at line {exc.lineno} column {exc.colno}; truncated?)'
        )
        raise _fail(source, what) from None
    return table_from_dict(doc, source, expect)


def truth_table_rows(record: TableRecord) -> list[dict[str, Any]]:
    """One dict per row: row index, sensor bits, actuator bits, field values, usage."""
    spec = record.spec
    out = []
    for r in range(spec.rows):
        sensors = row_bits(r, spec.n)
        actuators = [int(b) for b in record.table.rows[r]]
        values = spec.actuators.field_values(np.asarray(actuators))
        entry = {
            'row': r,
            'sensors': sensors,
            'actuators': actuators,
            'fields': {f.name: f.label(int(values[f.name])) for f in spec.actuators.fields},
        }
        if record.row_usage is not None:
            entry['used'] = int(record.row_usage[r])
        out.append(entry)
    return out


def to_csv(record: TableRecord) -> str:
    """The truth table as CSV: row, sensor bits, actuator bits, field values[, used]."""
    spec = record.spec
    header = ['row', *spec.sensors.names, *spec.actuators.names, *(f.name for f in spec.actuators.fields)]
    if record.row_usage is not None:
        header.append('used')
    lines = [','.join(header)]
    for entry in truth_table_rows(record):
        cells = [entry['row'], *entry['sensors'], *entry['actuators'], *entry['fields'].values()]
        if 'used' in entry:
            cells.append(entry['used'])
        lines.append(','.join(str(c) for c in cells))
    return '\n'.join(lines) + '\n'


def to_markdown(record: TableRecord, rules: dict[str, dict[str, str]] | None = None) -> str:
    """The table as Markdown: provenance, readable rules (if given) and the truth table."""
    spec = record.spec
    lines = [f'# Behavior table: {spec.task}', '']
    fit = 'unknown' if record.fitness is None else f'{record.fitness:.3f}'
    lines.append(f'- fitness: {fit}')
    for key, value in record.provenance.items():
        lines.append(f'- {key}: {value}')
    for key, value in (record.readings or {}).items():
        lines.append(f'- reading {key}: {json.dumps(value)}')
    lines.append(
        f'- {spec.n} sensor bits, {spec.m} actuator bits, {spec.rows} rows, genome length {spec.genome_length}'
    )
    lines.append(f'- row index = sensor bits as a binary number, {spec.sensors.names[0]} most significant')
    if rules:
        lines += ['', '## Rules', '']
        for field_name, by_value in rules.items():
            for value, expr in by_value.items():
                lines.append(f'- `{field_name} = {value}` when `{expr}`')
    lines += ['', '## Truth table', '']
    header = ['row', *spec.sensors.names, *(f.name for f in spec.actuators.fields)]
    if record.row_usage is not None:
        header.append('used')
    lines.append('| ' + ' | '.join(header) + ' |')
    lines.append('|' + '---|' * len(header))
    for entry in truth_table_rows(record):
        cells = [entry['row'], *entry['sensors'], *entry['fields'].values()]
        if 'used' in entry:
            cells.append(entry['used'] if entry['used'] else "unused (don't care)")
        lines.append('| ' + ' | '.join(str(c) for c in cells) + ' |')
    return '\n'.join(lines) + '\n'
