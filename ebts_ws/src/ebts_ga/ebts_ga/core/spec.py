"""Sensor and actuator layouts of a behavior table: named fields of bits."""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any

import numpy as np

_IDENTIFIER = re.compile(r'^[A-Za-z][A-Za-z0-9_]*$')


@dataclass(frozen=True)
class BitField:
    """A named group of ``bits`` Boolean bits, most significant first.

    A 1-bit field is one sensor or actuator bit (an IR hit, move/stop); a
    multi-bit field holds an unsigned integer (a 2-bit force grade 0..3, a
    3-bit direction 0..7). ``labels`` optionally names each value.
    """

    name: str
    bits: int = 1
    labels: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if not _IDENTIFIER.match(self.name):
            raise ValueError(f'field name {self.name!r} is not an identifier')
        if not 1 <= self.bits <= 16:
            raise ValueError(f'field {self.name!r}: bits must be 1..16, got {self.bits}')
        if self.labels and len(self.labels) != 2**self.bits:
            raise ValueError(f'field {self.name!r}: {2**self.bits} labels needed, got {len(self.labels)}')

    @property
    def bit_names(self) -> tuple[str, ...]:
        """Names of the field's bits: the field name, or ``name_b<k>`` MSB first."""
        if self.bits == 1:
            return (self.name,)
        return tuple(f'{self.name}_b{k}' for k in range(self.bits - 1, -1, -1))

    def label(self, value: int) -> str:
        """Human name of a value of this field."""
        return self.labels[value] if self.labels else str(value)

    def to_dict(self) -> dict[str, Any]:
        """Plain-data form, for table files and messages."""
        out: dict[str, Any] = {'name': self.name, 'bits': self.bits}
        if self.labels:
            out['labels'] = list(self.labels)
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> 'BitField':
        """Inverse of ``to_dict``."""
        return cls(str(data['name']), int(data.get('bits', 1)), tuple(data.get('labels', ())))


@dataclass(frozen=True)
class BitLayout:
    """An ordered list of fields: the n sensor bits or the m actuator bits of a table."""

    fields: tuple[BitField, ...]

    def __post_init__(self) -> None:
        names = self.names
        if not self.fields:
            raise ValueError('a layout needs at least one field')
        if len(set(names)) != len(names):
            raise ValueError(f'duplicate bit names in {names}')

    @classmethod
    def of(cls, *fields: BitField | str | tuple[str, int]) -> 'BitLayout':
        """Build from fields, bare names (1 bit) or ``(name, bits)`` pairs."""
        made = []
        for f in fields:
            if isinstance(f, BitField):
                made.append(f)
            elif isinstance(f, str):
                made.append(BitField(f))
            else:
                made.append(BitField(*f))
        return cls(tuple(made))

    @property
    def width(self) -> int:
        """Total number of bits."""
        return sum(f.bits for f in self.fields)

    @property
    def names(self) -> tuple[str, ...]:
        """Bit names in order (what table files call ``sensors`` / ``actuators``)."""
        return tuple(name for f in self.fields for name in f.bit_names)

    def offsets(self) -> list[tuple[BitField, int]]:
        """Each field with the index of its first bit."""
        out, at = [], 0
        for f in self.fields:
            out.append((f, at))
            at += f.bits
        return out

    def field_values(self, bits: np.ndarray) -> dict[str, np.ndarray]:
        """Decode bit vectors (..., width) into each field's integer value (...)."""
        bits = np.asarray(bits)
        values = {}
        for f, at in self.offsets():
            weights = 1 << np.arange(f.bits - 1, -1, -1)
            values[f.name] = bits[..., at : at + f.bits].astype(np.int64) @ weights
        return values

    def encode(self, **values: int) -> np.ndarray:
        """Bit vector (uint8) for the given field values (missing fields are 0)."""
        unknown = set(values) - {f.name for f in self.fields}
        if unknown:
            raise ValueError(f'unknown fields {sorted(unknown)}')
        out = np.zeros(self.width, dtype=np.uint8)
        for f, at in self.offsets():
            v = int(values.get(f.name, 0))
            if not 0 <= v < 2**f.bits:
                raise ValueError(f'field {f.name!r} takes 0..{2**f.bits - 1}, got {v}')
            out[at : at + f.bits] = [(v >> k) & 1 for k in range(f.bits - 1, -1, -1)]
        return out

    def to_list(self) -> list[dict[str, Any]]:
        """Plain-data form."""
        return [f.to_dict() for f in self.fields]

    @classmethod
    def from_list(cls, data: list[dict[str, Any]]) -> 'BitLayout':
        """Inverse of ``to_list``."""
        return cls(tuple(BitField.from_dict(d) for d in data))


@dataclass(frozen=True)
class TableSpec:
    """What a behavior table maps: a task's sensor layout to its actuator layout."""

    task: str
    sensors: BitLayout
    actuators: BitLayout

    @property
    def n(self) -> int:
        """Number of sensor bits."""
        return self.sensors.width

    @property
    def m(self) -> int:
        """Number of actuator bits."""
        return self.actuators.width

    @property
    def rows(self) -> int:
        """Number of rows, 2^n."""
        return 1 << self.n

    @property
    def genome_length(self) -> int:
        """G = 2^n * m (paper eq. 2)."""
        return self.rows * self.m

    def to_dict(self) -> dict[str, Any]:
        """Plain-data form."""
        return {'task': self.task, 'sensor_fields': self.sensors.to_list(), 'actuator_fields': self.actuators.to_list()}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> 'TableSpec':
        """Inverse of ``to_dict``."""
        return cls(
            str(data['task']), BitLayout.from_list(data['sensor_fields']), BitLayout.from_list(data['actuator_fields'])
        )
