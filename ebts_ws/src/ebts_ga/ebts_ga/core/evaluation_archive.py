"""Exact evaluation skipping: episodes already simulated, with the table rows they used.

A behavior table acts only through the rows it looks up, and an episode is
deterministic and starts from a reset. A genome that agrees with a simulated
one on every row that genome's episode e used (over all agents and frames)
therefore makes the same lookups at every frame of episode e, takes the
identical trajectory and has the identical outcome and row usage there:
that episode need not be simulated. A genome whose every episode has such a
match is not simulated at all; an exact copy is the special case. Episodes
are matched one by one, so a child whose change touches rows that only some
episodes of its parent used is simulated on those episodes only.

:class:`EvaluationArchive` keeps the last ``capacity`` simulations of one
episode; a match costs a few numpy operations over all of them.
:class:`EpisodeArchives` holds one per episode and plans a batch.
"""

from __future__ import annotations

from collections.abc import Iterable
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
    """The last ``capacity`` simulated genomes as packed bit planes, with masks of the rows they used."""

    def __init__(self, rows: int, actuator_bits: int, capacity: int = DEFAULT_CAPACITY):
        if capacity < 1:
            raise ValueError(f'capacity must be >= 1, got {capacity}')
        self.rows, self.m, self.capacity = rows, actuator_bits, capacity
        # A genome is kept as m bit planes (plane j: actuator bit j of every row), each packed into 64-bit
        # words, rows padded to a multiple of 64 with 0 (padding rows are never used). A match is then, per
        # archived genome, m word XORs, their OR and an AND with the used-row mask: a few words, not a
        # comparison per row (the coordinator matches every episode of every child between generations).
        self._padded = -(-rows // 64) * 64
        words = self._padded // 64
        self._planes = np.zeros((actuator_bits, capacity, words), np.uint64)  # plane-major: contiguous per plane
        self._used = np.zeros((capacity, words), np.uint64)  # rows used, packed little-endian
        self._entries: list[Match | None] = [None] * capacity
        self._next = 0  # slots are filled in order, then reused oldest first
        self.size = 0

    def _packed(self, rows: npt.NDArray[np.bool_]) -> npt.NDArray[np.uint64]:
        """Padded row masks (..., padded) as 64-bit words (..., padded / 64)."""
        words: npt.NDArray[np.uint64] = np.packbits(rows, axis=-1, bitorder='little').view(np.uint64)
        return words

    def bit_planes(self, genome: npt.ArrayLike) -> npt.NDArray[np.uint64]:
        """A genome as :meth:`match_planes` takes it: its bit planes, (m, padded / 64) words."""
        bits = np.zeros((self.m, self._padded), bool)
        bits[:, : self.rows] = np.asarray(genome, dtype=np.uint8).reshape(self.rows, self.m).T != 0
        return self._packed(bits)

    def add(self, genome: npt.ArrayLike, row_usage: npt.ArrayLike, generation: int, index: int, payload: Any) -> None:
        """Keep a simulated genome, the rows its evaluation used (usage > 0) and ``payload`` (its result)."""
        slot = self._next
        self._planes[:, slot] = self.bit_planes(genome)
        used = np.zeros(self._padded, bool)
        used[: self.rows] = np.asarray(row_usage).reshape(self.rows) > 0
        self._used[slot] = self._packed(used)
        self._entries[slot] = Match(generation, index, payload)
        self._next = (slot + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)

    def match(self, genome: npt.ArrayLike) -> Match | None:
        """The oldest archived evaluation ``genome`` agrees with on every used row, or None."""
        return self.match_planes(self.bit_planes(genome))

    def match_planes(self, planes: npt.NDArray[np.uint64]) -> Match | None:
        """:meth:`match` for a genome already turned into :meth:`bit_planes`."""
        if self.size == 0:
            return None
        size = self.size
        differs = self._planes[0, :size] ^ planes[0]
        for plane in range(1, self.m):
            differs |= self._planes[plane, :size] ^ planes[plane]
        differs &= self._used[:size]
        fits = np.flatnonzero(~differs.any(axis=1))
        if fits.size == 0:
            return None
        age_order = (fits - self._next) % self.capacity  # the next slot to be filled holds the oldest entry
        return self._entries[int(fits[np.argmin(age_order)])]


@dataclass(frozen=True)
class BatchPlan:
    """What a batch needs: per genome index, the episodes to simulate and the archived episodes to reuse."""

    simulate: dict[int, list[int]]  # index -> episodes to simulate (ascending; absent: none)
    reused: dict[int, dict[int, Match]]  # index -> episode -> the archived simulation it agrees with

    def complete_without_simulation(self, index: int) -> bool:
        """Whether every episode of genome ``index`` is reused."""
        return index not in self.simulate


class EpisodeArchives:
    """One :class:`EvaluationArchive` per episode: the skipping of a run."""

    def __init__(self, episodes: int, rows: int, actuator_bits: int, capacity: int = DEFAULT_CAPACITY):
        self._archives = [EvaluationArchive(rows, actuator_bits, capacity) for _ in range(episodes)]

    def add(
        self, genome: npt.ArrayLike, episode: int, row_usage: npt.ArrayLike, generation: int, index: int, payload: Any
    ) -> None:
        """Keep a simulated episode of a genome: the rows it used (usage > 0) and ``payload`` (its outcome)."""
        self._archives[episode].add(genome, row_usage, generation, index, payload)

    def plan(self, genomes: npt.NDArray[np.uint8], indices: Iterable[int]) -> BatchPlan:
        """Match every episode of each genome ``indices`` of ``genomes`` (the others are not asked for)."""
        simulate: dict[int, list[int]] = {}
        reused: dict[int, dict[int, Match]] = {}
        for index in indices:
            planes = self._archives[0].bit_planes(genomes[index])  # the same in every episode's archive
            for episode, archive in enumerate(self._archives):
                match = archive.match_planes(planes)
                if match is None:
                    simulate.setdefault(int(index), []).append(episode)
                else:
                    reused.setdefault(int(index), {})[episode] = match
        return BatchPlan(simulate, reused)


def plan_everything(indices: Iterable[int], episodes: int) -> BatchPlan:
    """The plan without skipping: every episode of every genome is simulated."""
    return BatchPlan({int(i): list(range(episodes)) for i in indices}, {})


class EvaluationSkipping:
    """The driver of a run's skipping, the same in a distributed run and in one process.

    It plans each batch (every episode simulated when skipping is off), keeps
    each genome's simulated episodes in the archives, in the order given, and
    counts the genomes simulated on at least one episode and the episodes
    simulated. A run's result does not depend on ``skip``; its cost does.
    """

    def __init__(
        self,
        episodes: int,
        rows: int,
        actuator_bits: int,
        *,
        skip: bool,
        simulations: int = 0,
        simulated_episodes: int = 0,
    ):
        """``simulations`` and ``simulated_episodes``: the counts so far (a resumed run's checkpoint)."""
        self.episodes = episodes
        self.archives = EpisodeArchives(episodes, rows, actuator_bits) if skip else None
        self.simulations = simulations
        self.simulated_episodes = simulated_episodes

    def plan(self, genomes: npt.NDArray[np.uint8], indices: Iterable[int]) -> BatchPlan:
        """Which episodes of genomes ``indices`` to simulate, and which archived ones each reuses."""
        if self.archives is None:
            return plan_everything(indices, self.episodes)
        return self.archives.plan(genomes, indices)

    def remember(
        self, genome: npt.ArrayLike, episode: int, row_usage: npt.ArrayLike, generation: int, index: int, payload: Any
    ) -> None:
        """Archive one simulated episode without counting it (a resumed run refilling its archives)."""
        if self.archives is not None:
            self.archives.add(genome, episode, row_usage, generation, index, payload)

    def simulated(
        self, genome: npt.ArrayLike, generation: int, index: int, episodes: Iterable[tuple[int, npt.ArrayLike, Any]]
    ) -> None:
        """Count genome ``index`` of ``generation`` and archive its simulated (episode, row usage, outcome)s."""
        done = list(episodes)
        self.simulations += bool(done)
        self.simulated_episodes += len(done)
        for episode, usage, outcome in done:
            self.remember(genome, episode, usage, generation, index, outcome)
