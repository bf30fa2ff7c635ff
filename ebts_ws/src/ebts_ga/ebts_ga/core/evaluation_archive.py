"""Exact evaluation skipping: genomes already evaluated, with the table rows their evaluation used.

A behavior table acts only through the rows it looks up, and an evaluation
is deterministic. A genome that agrees with an evaluated one on every row
that evaluation used (over all agents, episodes and frames) therefore makes
the same lookups at every frame, takes the identical trajectory and has the
identical fitness, episodes and row usage: it need not be simulated. An
exact copy is the special case. The archive keeps the last ``capacity``
evaluated genomes; a match costs a few numpy operations over all of them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

DEFAULT_CAPACITY = 4096


@dataclass(frozen=True)
class Match:
    """An archived evaluation a genome can reuse: where it was simulated, and what the caller kept of it."""

    generation: int
    index: int
    payload: Any


class EvaluationArchive:
    """The last ``capacity`` simulated genomes as rows of actuator values, with masks of the rows they used."""

    def __init__(self, rows: int, actuator_bits: int, capacity: int = DEFAULT_CAPACITY):
        if capacity < 1:
            raise ValueError(f'capacity must be >= 1, got {capacity}')
        self.rows, self.m, self.capacity = rows, actuator_bits, capacity
        self._weights = (1 << np.arange(actuator_bits - 1, -1, -1)).astype(np.uint16)
        self._values = np.zeros((capacity, rows), np.uint16)  # each row's m actuator bits as one number
        self._used = np.zeros((capacity, rows), bool)
        self._entries: list[Match | None] = [None] * capacity
        self._next = 0  # slots are filled in order, then reused oldest first
        self.size = 0

    def _row_values(self, genome: npt.ArrayLike) -> npt.NDArray[np.uint16]:
        bits = np.asarray(genome, dtype=np.uint16).reshape(self.rows, self.m)
        return bits @ self._weights

    def add(self, genome: npt.ArrayLike, row_usage: npt.ArrayLike, generation: int, index: int, payload: Any) -> None:
        """Keep a simulated genome, the rows its evaluation used (usage > 0) and ``payload`` (its result)."""
        slot = self._next
        self._values[slot] = self._row_values(genome)
        self._used[slot] = np.asarray(row_usage).reshape(self.rows) > 0
        self._entries[slot] = Match(generation, index, payload)
        self._next = (slot + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)

    def match(self, genome: npt.ArrayLike) -> Match | None:
        """The oldest archived evaluation ``genome`` agrees with on every used row, or None."""
        if self.size == 0:
            return None
        values = self._row_values(genome)
        differs = (self._values[: self.size] != values) & self._used[: self.size]
        fits = np.flatnonzero(~differs.any(axis=1))
        if fits.size == 0:
            return None
        age_order = (fits - self._next) % self.capacity  # the next slot to be filled holds the oldest entry
        return self._entries[int(fits[np.argmin(age_order)])]
