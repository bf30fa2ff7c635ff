"""Behavior tables: genome <-> rows, and the sensor-bits -> actuator-bits lookup.

See the package docstring for the row-index convention.
"""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .spec import TableSpec


def row_indices(sensor_bits: np.ndarray) -> np.ndarray:
    """Row index of each sensor-bit vector (..., n): the bits as a binary number, S1 first."""
    bits = np.asarray(sensor_bits)
    n = bits.shape[-1]
    weights = (1 << np.arange(n - 1, -1, -1)).astype(np.int64)
    return bits.astype(np.int64) @ weights


def validate_genome(genome: object, length: int) -> np.ndarray:
    """Return ``genome`` as a uint8 array of 0/1 of ``length``, or raise ValueError."""
    arr = np.asarray(genome)
    if arr.ndim != 1 or arr.shape[0] != length:
        raise ValueError(f'genome must hold {length} bits, got shape {arr.shape}')
    if arr.dtype == bool:
        return arr.astype(np.uint8)
    if not np.issubdtype(arr.dtype, np.number):
        raise ValueError(f'genome must be numeric 0/1, got dtype {arr.dtype}')
    if not np.all((arr == 0) | (arr == 1)):
        bad = np.flatnonzero((arr != 0) & (arr != 1))[0]
        raise ValueError(f'genome bit {bad} is {arr[bad]!r}, not 0 or 1')
    return arr.astype(np.uint8)


class BehaviorTable:
    """A behavior table of ``spec``: 2^n rows of m actuator bits, built from a genome."""

    def __init__(self, spec: TableSpec, genome: Sequence[int] | np.ndarray):
        self.spec = spec
        self.genome = validate_genome(genome, spec.genome_length)
        self.genome.setflags(write=False)
        self.rows = self.genome.reshape(spec.rows, spec.m)

    @classmethod
    def from_rows(cls, spec: TableSpec, rows: np.ndarray) -> 'BehaviorTable':
        """Build from a (2^n, m) array of actuator bits."""
        rows = np.asarray(rows)
        if rows.shape != (spec.rows, spec.m):
            raise ValueError(f'rows must have shape {(spec.rows, spec.m)}, got {rows.shape}')
        return cls(spec, rows.reshape(-1))

    @classmethod
    def from_function(cls, spec: TableSpec, rule) -> 'BehaviorTable':
        """Build by calling ``rule(sensor_field_values: dict) -> dict of actuator field values``.

        Handy for hand-written tables (e.g. a Braitenberg vehicle).
        """
        all_bits = ((np.arange(spec.rows)[:, None] >> np.arange(spec.n - 1, -1, -1)) & 1)
        rows = np.zeros((spec.rows, spec.m), dtype=np.uint8)
        for r in range(spec.rows):
            sensed = {k: int(v) for k, v in spec.sensors.field_values(all_bits[r]).items()}
            rows[r] = spec.actuators.encode(**rule(sensed))
        return cls.from_rows(spec, rows)

    def lookup(self, sensor_bits: np.ndarray) -> np.ndarray:
        """Actuator bits (..., m) for sensor-bit vectors (..., n): the hot path, vectorised."""
        return self.rows[row_indices(sensor_bits)]

    def lookup_rows(self, rows: np.ndarray) -> np.ndarray:
        """Actuator bits for precomputed row indices."""
        return self.rows[rows]

    def lookup_one(self, sensor_bits: Sequence[int | bool]) -> tuple[int, np.ndarray]:
        """(row index, actuator bits) for one agent's sensor bits, checked."""
        bits = np.asarray(sensor_bits, dtype=np.int64)
        if bits.shape != (self.spec.n,) or not np.all((bits == 0) | (bits == 1)):
            raise ValueError(f'expected {self.spec.n} sensor bits of 0/1, got {list(sensor_bits)}')
        row = int(row_indices(bits))
        return row, self.rows[row].copy()

    def genome_string(self) -> str:
        """The genome as a string of '0'/'1', rows in index order."""
        return ''.join('1' if b else '0' for b in self.genome)

    def __eq__(self, other: object) -> bool:
        return (isinstance(other, BehaviorTable) and other.spec == self.spec
                and np.array_equal(other.genome, self.genome))

    def __repr__(self) -> str:
        return f'BehaviorTable({self.spec.task!r}, n={self.spec.n}, m={self.spec.m})'


def row_usage(sensor_bits: np.ndarray, n: int) -> np.ndarray:
    """How often each of the 2^n rows was selected by the visited sensor states (..., n)."""
    rows = row_indices(np.asarray(sensor_bits).reshape(-1, n))
    return np.bincount(rows, minlength=1 << n).astype(np.int64)
