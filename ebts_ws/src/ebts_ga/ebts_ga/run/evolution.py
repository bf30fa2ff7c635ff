"""A distributed run in progress, without ROS: its store, its GA, and what is kept between generations.

The coordinator node feeds it fitness as answers arrive and asks it for the
next batch; this class owns the bookkeeping a generation needs (the answers
of the generation in flight, the row usage of the current population for the
best table's file, the elapsed time across sessions) and composes the
checkpoint that makes a run resumable. With skipping on it keeps the
archives of simulated episodes (ebts_ga.core.evaluation_archive): an episode
of a child that agrees with an archived simulation of that episode on every
row it used is not simulated but given that outcome.
"""

from __future__ import annotations

import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from ..core import GenerationRecord, SimpleGA
from ..core.evaluation_archive import BatchPlan, EvaluationSkipping
from .outputs import write_run_outputs
from .store import RunStore


@dataclass
class CompletedGeneration:
    """What a generation left: its record, the answers that counted (by index), its rate and the best so far."""

    record: GenerationRecord
    answers: dict[int, Any]
    evals_per_s: float
    elapsed_s: float
    best: npt.NDArray[np.uint8]
    best_fitness: float
    simulations: int  # evaluations simulated (on at least one episode) in the run so far
    simulated_episodes: int  # episodes simulated in the run so far (the others were reused)
    state: dict[str, Any]  # the checkpoint after this generation


@dataclass(frozen=True)
class Simulated:
    """An episode simulated earlier in the run, as the record holds it (to refill the archives on resume)."""

    generation: int
    index: int
    episode: int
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
        """``skip``: evaluation skipping on; ``recorded`` (resume): the simulated episodes of the record, in order."""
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
        simulations = int((checkpoint or {}).get('simulations', self.ga.evaluations))
        self.episodes = self.config.params().episodes
        simulated_episodes = int((checkpoint or {}).get('simulated_episodes', simulations * self.episodes))
        spec = self.config.spec
        self.skipping = EvaluationSkipping(
            self.episodes, spec.rows, spec.m, skip=skip, simulations=simulations, simulated_episodes=simulated_episodes
        )
        for r in recorded:
            self.skipping.remember(r.bits, r.episode, r.row_usage, r.generation, r.index, r.payload)

    @property
    def done(self) -> bool:
        """Whether every planned generation is complete."""
        return self.ga.generation + 1 >= self.config.generations

    @property
    def next_generation(self) -> int:
        """The generation being (or about to be) evaluated."""
        return self.ga.generation + 1

    def start_batch(self) -> BatchPlan | None:
        """Ask the GA for the next generation if none is in flight: which episodes to simulate, which reuse.

        The caller reports each genome once all its episodes are known, simulated or reused.
        """
        if self.batch is not None:
            return None
        self.batch = self.ga.ask()
        self.generation_started = self.clock()
        return self.skipping.plan(self.batch, [int(i) for i in self.ga.missing])

    def report(
        self,
        index: int,
        fitness: float,
        row_usage: list[int],
        answer: Any,
        simulated: Sequence[tuple[int, list[int], Any]] = (),
    ) -> CompletedGeneration | None:
        """The fitness of genome ``index`` (``answer`` is kept for the record); completes the generation if last.

        ``simulated``: (episode, its row usage, its outcome) of each episode that was simulated, in order.
        A second report of a genome is ignored, as the GA ignores it: the first one counts, record included.
        """
        if index in self.answers:
            return None
        self.answers[index] = (answer, row_usage, list(simulated))
        generation = self.next_generation
        record = self.ga.report(index, fitness)
        return None if record is None else self._complete(record, generation)

    def _complete(self, record: GenerationRecord, generation: int) -> CompletedGeneration:
        now = self.clock()
        finished, self.answers = self.answers, {}
        assert self.batch is not None and self.ga.population is not None  # a generation was just completed
        for index in sorted(finished):  # in index order, so a resumed run refills them identically from the record
            self.skipping.simulated(self.batch[index], generation, index, finished[index][2])
        rate = len(finished) / max(now - self.generation_started, 1e-9)
        population_keys = {g.tobytes() for g in self.ga.population}
        self.usage = {k: v for k, v in self.usage.items() if k in population_keys}
        for index, (_, usage, _) in finished.items():
            key = self.batch[index].tobytes()
            if key in population_keys:
                self.usage[key] = list(usage)
        elapsed = self.elapsed_before + now - self.started
        state = {
            'ga': self.ga.to_dict(include_history=False),
            'elapsed_s': elapsed,
            'usage': {k.hex(): v for k, v in self.usage.items()},
            'simulations': self.skipping.simulations,
            'simulated_episodes': self.skipping.simulated_episodes,
        }
        self.batch = None
        best, best_fitness = self.ga.best()
        answers = {i: a for i, (a, _, _) in finished.items()}
        return CompletedGeneration(
            record,
            answers,
            rate,
            elapsed,
            best,
            best_fitness,
            self.skipping.simulations,
            self.skipping.simulated_episodes,
            state,
        )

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
