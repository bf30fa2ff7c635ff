"""Behavior tables: genome <-> rows, and the sensor-bits -> actuator-bits lookup.

See the package docstring for the row-index convention.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import numpy.typing as npt

from .genome import genome_to_string, validate_genome
from .spec import TableSpec


def row_indices(sensor_bits: npt.ArrayLike) -> npt.NDArray[np.int64]:
    """Row index of each sensor-bit vector (..., n): the bits as a binary number, S1 first."""
    bits = np.asarray(sensor_bits)
    n = bits.shape[-1]
    weights = (1 << np.arange(n - 1, -1, -1)).astype(np.int64)
    rows: npt.NDArray[np.int64] = bits.astype(np.int64) @ weights
    return rows


def row_bits(row: int, n: int) -> list[int]:
    """The n sensor bits that select ``row`` (the inverse of :func:`row_indices`), S1 first."""
    return [(row >> k) & 1 for k in range(n - 1, -1, -1)]


def row_counts(rows: npt.ArrayLike, n_rows: int) -> npt.NDArray[np.int64]:
    """How often each row index occurs in each entry of the first axis: (A, ...) -> (A, n_rows)."""
    rows = np.asarray(rows, dtype=np.int64)
    a = rows.shape[0]
    flat = (np.arange(a)[:, None] * n_rows + rows.reshape(a, -1)).ravel()
    counts: npt.NDArray[np.int64] = np.bincount(flat, minlength=a * n_rows).reshape(a, n_rows)
    return counts


def row_usage(sensor_bits: npt.ArrayLike, n: int) -> npt.NDArray[np.int64]:
    """How often each of the 2^n rows was selected by the visited sensor states (..., n)."""
    rows = row_indices(np.asarray(sensor_bits).reshape(-1, n))
    usage: npt.NDArray[np.int64] = row_counts(rows[None, :], 1 << n)[0]
    return usage


class BehaviorTable:
    """A behavior table of ``spec``: 2^n rows of m actuator bits, built from a genome."""

    def __init__(self, spec: TableSpec, genome: Sequence[int] | npt.NDArray[np.integer] | npt.NDArray[np.bool_]):
        self.spec = spec
        self.genome = validate_genome(genome, spec.genome_length)
        self.genome.setflags(write=False)
        self.rows = self.genome.reshape(spec.rows, spec.m)

    @classmethod
    def from_rows(cls, spec: TableSpec, rows: npt.ArrayLike) -> 'BehaviorTable':
        """Build from a (2^n, m) array of actuator bits."""
        rows = np.asarray(rows)
        if rows.shape != (spec.rows, spec.m):
            raise ValueError(f'rows must have shape {(spec.rows, spec.m)}, got {rows.shape}')
        return cls(spec, rows.reshape(-1))

    @classmethod
    def from_function(cls, spec: TableSpec, rule: Callable[[dict[str, int]], dict[str, int]]) -> 'BehaviorTable':
        """Build by calling ``rule(sensor_field_values: dict) -> dict of actuator field values``.

        Handy for hand-written tables (e.g. a Braitenberg vehicle).
        """
        rows = np.zeros((spec.rows, spec.m), dtype=np.uint8)
        for r in range(spec.rows):
            sensed = {k: int(v) for k, v in spec.sensors.field_values(np.array(row_bits(r, spec.n))).items()}
            rows[r] = spec.actuators.encode(**rule(sensed))
        return cls.from_rows(spec, rows)

    def lookup(self, sensor_bits: npt.ArrayLike) -> npt.NDArray[np.uint8]:
        """Actuator bits (..., m) for sensor-bit vectors (..., n): the hot path, vectorised."""
        found: npt.NDArray[np.uint8] = self.rows[row_indices(sensor_bits)]
        return found

    def lookup_rows(self, rows: npt.ArrayLike) -> npt.NDArray[np.uint8]:
        """Actuator bits for precomputed row indices."""
        found: npt.NDArray[np.uint8] = self.rows[np.asarray(rows, dtype=np.intp)]
        return found

    def lookup_one(self, sensor_bits: Sequence[int | bool]) -> tuple[int, npt.NDArray[np.uint8]]:
        """(row index, actuator bits) for one agent's sensor bits, checked."""
        bits = np.asarray(sensor_bits, dtype=np.int64)
        if bits.shape != (self.spec.n,) or not np.all((bits == 0) | (bits == 1)):
            raise ValueError(f'expected {self.spec.n} sensor bits of 0/1, got {list(sensor_bits)}')
        row = int(row_indices(bits))
        return row, self.rows[row].copy()

    def genome_string(self) -> str:
        """The genome as a string of '0'/'1', rows in index order."""
        return genome_to_string(self.genome)

    def __eq__(self, other: object) -> bool:
        return (
            isinstance(other, BehaviorTable) and other.spec == self.spec and np.array_equal(other.genome, self.genome)
        )

    def __repr__(self) -> str:
        return f'BehaviorTable({self.spec.task!r}, n={self.spec.n}, m={self.spec.m})'
