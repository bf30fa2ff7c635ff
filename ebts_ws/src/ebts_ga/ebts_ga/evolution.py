"""A distributed run in progress, without ROS: its store, its GA, and what is kept between generations.

The coordinator node feeds it fitness as answers arrive and asks it for the
next batch; this class owns the bookkeeping a generation needs (the answers
of the generation in flight, the row usage of the current population for the
best table's file, the elapsed time across sessions) and composes the
checkpoint that makes a run resumable. With skipping on it keeps the
archive of simulated genomes (ebts_ga.core.evaluation_archive): a child that
agrees with one of them on every row its evaluation used is not simulated
but given that evaluation.
"""

from __future__ import annotations

import time
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from .core import GenerationRecord, SimpleGA
from .core.evaluation_archive import EvaluationArchive, Match
from .run_outputs import write_run_outputs
from .run_store import RunStore


@dataclass
class CompletedGeneration:
    """What a generation left: its record, the answers that counted (by index), its rate and the best so far."""

    record: GenerationRecord
    answers: dict[int, Any]
    evals_per_s: float
    elapsed_s: float
    best: npt.NDArray[np.uint8]
    best_fitness: float
    simulations: int  # evaluations simulated in the run so far (the others were reused)
    state: dict[str, Any]  # the checkpoint after this generation


@dataclass(frozen=True)
class Started:
    """A generation's genomes to evaluate: those to simulate, and those that reuse an archived evaluation."""

    simulate: list[int]
    reused: dict[int, Match]


@dataclass(frozen=True)
class Simulated:
    """A genome simulated earlier in the run, as the record holds it (to refill the archive on resume)."""

    generation: int
    index: int
    bits: npt.NDArray[np.uint8]
    row_usage: list[int]
    payload: Any


class Evolution:
    """One run (new or resumed) from its store to its last generation."""

    def __init__(
        self,
        store: RunStore,
        clock: Any = time.monotonic,
        *,
        skip: bool = False,
        recorded: Iterable[Simulated] = (),
    ):
        """``skip``: evaluation skipping on; ``recorded`` (resume): the simulated genomes of the record, in order."""
        self.store = store
        self.config = store.config
        self.clock = clock
        checkpoint = store.checkpoint
        self.ga = SimpleGA.from_dict(checkpoint['ga'], store.history()) if checkpoint else self.config.new_ga()
        self.elapsed_before = float(checkpoint.get('elapsed_s', 0.0)) if checkpoint else 0.0
        self.started = clock()
        self.generation_started = self.started
        self.batch: npt.NDArray[np.uint8] | None = None
        self.answers: dict[int, Any] = {}
        saved_usage = (checkpoint or {}).get('usage', {})
        # row usage of the genomes in the population, by genome bytes: the best table's file shows it
        self.usage: dict[bytes, list[int]] = {bytes.fromhex(k): v for k, v in saved_usage.items()}
        self.simulations = int((checkpoint or {}).get('simulations', self.ga.evaluations))
        spec = self.config.spec
        self.archive = EvaluationArchive(spec.rows, spec.m) if skip else None
        self.reused: set[int] = set()  # genomes of the generation in flight that were not simulated
        if self.archive is not None:
            for r in recorded:
                self.archive.add(r.bits, r.row_usage, r.generation, r.index, r.payload)

    @property
    def done(self) -> bool:
        """Whether every planned generation is complete."""
        return self.ga.generation + 1 >= self.config.generations

    @property
    def next_generation(self) -> int:
        """The generation being (or about to be) evaluated."""
        return self.ga.generation + 1

    def start_batch(self) -> Started | None:
        """Ask the GA for the next generation if none is in flight: which genomes to simulate, which reuse.

        The caller reports the reused ones (with their match's evaluation) and has the others simulated.
        """
        if self.batch is not None:
            return None
        self.batch = self.ga.ask()
        self.generation_started = self.clock()
        simulate, reused = [], {}
        for i in self.ga.missing:
            match = None if self.archive is None else self.archive.match(self.batch[i])
            if match is None:
                simulate.append(int(i))
            else:
                reused[int(i)] = match
        self.reused = set(reused)
        return Started(simulate, reused)

    def report(self, index: int, fitness: float, row_usage: list[int], answer: Any) -> CompletedGeneration | None:
        """The fitness of genome ``index`` (``answer`` is kept for the record); completes the generation if last."""
        self.answers[index] = (answer, row_usage)
        generation = self.next_generation
        record = self.ga.report(index, fitness)
        return None if record is None else self._complete(record, generation)

    def _complete(self, record: GenerationRecord, generation: int) -> CompletedGeneration:
        now = self.clock()
        finished, self.answers = self.answers, {}
        assert self.batch is not None and self.ga.population is not None  # a generation was just completed
        simulated = sorted(i for i in finished if i not in self.reused)
        self.simulations += len(simulated)
        if self.archive is not None:  # in index order, so a resumed run refills it identically from the record
            for index in simulated:
                answer, usage = finished[index]
                self.archive.add(self.batch[index], usage, generation, index, answer)
        rate = len(finished) / max(now - self.generation_started, 1e-9)
        population_keys = {g.tobytes() for g in self.ga.population}
        self.usage = {k: v for k, v in self.usage.items() if k in population_keys}
        for index, (_, usage) in finished.items():
            key = self.batch[index].tobytes()
            if key in population_keys:
                self.usage[key] = list(usage)
        elapsed = self.elapsed_before + now - self.started
        state = {
            'ga': self.ga.to_dict(include_history=False),
            'elapsed_s': elapsed,
            'usage': {k.hex(): v for k, v in self.usage.items()},
            'simulations': self.simulations,
        }
        self.batch = None
        self.reused = set()
        best, best_fitness = self.ga.best()
        answers = {i: a for i, (a, _) in finished.items()}
        return CompletedGeneration(record, answers, rate, elapsed, best, best_fitness, self.simulations, state)

    def save(self, done: CompletedGeneration) -> None:
        """Checkpoint a completed generation (call once its messages are flushed to the bag)."""
        self.store.save_checkpoint(done.state, done.record)

    def write_outputs(self) -> None:
        """Best table, rules, plot and history of the run so far (nothing before generation 0 is complete)."""
        if self.ga.population is None:
            return
        best, _ = self.ga.best()
        usage = self.usage.get(best.tobytes())
        write_run_outputs(self.store.directory, self.config, self.ga, usage)
