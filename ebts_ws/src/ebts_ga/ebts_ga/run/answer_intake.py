"""A generation's answers, from a worker's EvaluationResult to the GA (no rclpy).

:class:`AnswerIntake` takes every EvaluationResult the coordinator hears.
In order: another run's traffic is dropped; a signature that does not
verify makes a FORGED event; an answer to no open request (late, repeated,
or for another worker) a LATE_RESULT or MALFORMED one; every field is then
checked against the request (:func:`~ebts_ga.run.answers.check_results`), and
an answer that does not fit is ignored whole (MALFORMED, the request stays
open). An error status is the worker's problem: its episodes are evaluated
again elsewhere, and a genome that fails ``max_attempts`` times stops the
run. An OK episode counts once; ``verify_fraction`` of them, chosen by a
hash of run, generation and unit, count only once a second worker gave
the same bits, and two that differ stop the run. A genome whose every
episode is known is reported to the Evolution; the generation it completes
goes to ``completed``.

Work is shared out by episode: unit u is episode u % episodes of genome
u // episodes.
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable
from typing import Any, NamedTuple, Protocol

import numpy as np
import numpy.typing as npt

from ebts_msgs.msg import EpisodeResult, Fitness, WorkerEvent

from ..core.evaluation_archive import BatchPlan
from ..core.tasks.scoring import fitness_sum
from ..ros.convert import reused_episode_msg, summed_row_usage
from .answers import AnswerShape, MalformedAnswerError, check_results, episode_difference, status_name
from .evolution import CompletedGeneration, Evolution
from .scheduler import Scheduler, by_genome


class Evaluated(NamedTuple):
    """A genome whose every episode is known; its Individual message is built when it is recorded."""

    generation: int
    genome_index: int
    bits: npt.NDArray[np.uint8]
    episodes: list[EpisodeResult]  # in episode order, simulated or reused
    workers: str  # who simulated them, comma-separated


class Events(Protocol):
    """Where the intake tells what it saw about a worker (the coordinator records and logs it)."""

    def worker_event(self, worker_id: str, kind: int, detail: str = '') -> None:
        """A worker event (WorkerEvent.*), recorded."""

    def forged(self, worker_id: str, detail: str) -> None:
        """A message under a worker's id that its signature does not verify."""


class AnswerIntake:
    """Every answer of a run, checked, counted once and handed to the GA genome by genome."""

    def __init__(
        self,
        run_id: str,
        shape: AnswerShape,
        scheduler: Scheduler,
        evolution: Evolution,
        events: Events,
        completed: Callable[[CompletedGeneration], None],
        *,
        refusal: Callable[[Any], str] = lambda _: '',
        max_attempts: int = 3,
        verify_fraction: float = 0.0,
        resume_hint: str = '',
    ):
        self.run_id = run_id
        self.shape = shape
        self.episodes = shape.episodes
        self.scheduler = scheduler
        self.evolution = evolution
        self.events = events
        self.completed = completed
        self.refusal = refusal  # why a message's signature is refused ('' when it is not)
        self.max_attempts = max_attempts
        self.verify_fraction = verify_fraction
        self.resume_hint = resume_hint
        self.failure = ''  # why the run stops: a genome no worker could evaluate, or two answers that disagree
        self.checked = 0  # evaluations repeated on a second worker, all identical
        self._episode_results: dict[int, dict[int, tuple[EpisodeResult, str]]] = {}  # genome -> episode -> ...
        self._first_answers: dict[int, tuple[EpisodeResult, str]] = {}  # unit -> its evaluation awaiting a check

    @property
    def awaiting_check(self) -> bool:
        """Whether an evaluation waits for a second worker to repeat it."""
        return bool(self._first_answers)

    def episodes_by_genome(self, units: list[int]) -> list[tuple[int, list[int]]]:
        """Units as (genome index, its episodes), genome by genome, in order."""
        return by_genome(units, self.episodes)

    def start_generation(self, generation: int, plan: BatchPlan) -> CompletedGeneration | None:
        """Hand the generation's episodes to simulate to the scheduler, and fill in those it reuses.

        Returns the completed generation when nothing is left to simulate.
        """
        units = [i * self.episodes + e for i, episodes in sorted(plan.simulate.items()) for e in episodes]
        self.scheduler.start_generation(generation, units)
        self._first_answers = {}
        self._episode_results = {}
        done = None
        for index, matches in sorted(plan.reused.items()):
            self._episode_results[index] = {  # a payload is (the simulated episode, who simulated it)
                e: (reused_episode_msg(m.payload[0], m.generation, m.index), m.payload[1]) for e, m in matches.items()
            }
            if plan.complete_without_simulation(index):
                done = self._genome_complete(index)
        return done

    def take(self, msg: Any) -> None:
        """One EvaluationResult, from anyone on the domain."""
        if self.evolution.batch is None or self.failure:
            return
        if msg.run_id != self.run_id and msg.request_id not in self.scheduler.outstanding:
            return  # another run's traffic
        refusal = self.refusal(msg)
        if refusal:
            self.events.forged(msg.worker_id, f'result for request {msg.request_id} {refusal}; ignored')
            return
        assignment = self.scheduler.awaited(msg.request_id, msg.worker_id)
        if msg.run_id != self.run_id:
            if assignment is not None:  # our request, answered under another run
                self._malformed(msg.worker_id, f'request {msg.request_id}: answered as run {msg.run_id!r}')
            return  # otherwise another run's traffic
        if assignment is None:
            why = self.scheduler.rejection(msg.request_id, msg.worker_id)
            kind = WorkerEvent.MALFORMED if why.malformed else WorkerEvent.LATE_RESULT
            self.events.worker_event(msg.worker_id, kind, why.detail)
            return
        work = self.episodes_by_genome(assignment.indices)
        try:  # every field, before anything reaches the GA or the record
            check_results(msg.results, assignment.generation, work, self.shape)
        except MalformedAnswerError as exc:
            self._malformed(msg.worker_id, f'request {msg.request_id}: {exc}')
            return
        self.scheduler.answer(msg.request_id, msg.worker_id)
        if all(result.status == Fitness.STATUS_OK for result in msg.results):  # its time is for the whole share
            self.scheduler.measured(msg.worker_id, len(assignment.indices), float(msg.eval_seconds))
        for result, (index, episodes) in zip(msg.results, work, strict=True):
            if result.status != Fitness.STATUS_OK:
                if assignment.generation == self.scheduler.generation and not self.failure:
                    self._retry(result, episodes, msg.worker_id)
                continue
            for episode in result.episodes:
                if assignment.generation != self.scheduler.generation or self.failure:
                    return  # that generation is complete (its last answer came in this message), or the run stops
                self._accept(index, episode, msg.worker_id)

    def to_check(self, unit: int) -> bool:
        """Whether this episode of the current generation is evaluated twice (``verify_fraction`` of them).

        The choice hashes run, generation and unit, so it draws nothing from the GA's random stream.
        """
        if self.verify_fraction <= 0.0:
            return False
        digest = hashlib.sha256(f'{self.run_id}/{self.scheduler.generation}/{unit}'.encode()).digest()
        return int.from_bytes(digest[:8], 'big') < self.verify_fraction * 2.0**64

    def _accept(self, index: int, episode: EpisodeResult, worker_id: str) -> None:
        unit = index * self.episodes + int(episode.episode)
        if self.to_check(unit):
            first = self._first_answers.pop(unit, None)
            if first is None:  # evaluated once: another worker repeats it before it counts
                self._first_answers[unit] = (episode, worker_id)
                self.scheduler.check_elsewhere(unit, worker_id)
                return
            difference = episode_difference(first[0], episode)
            if difference:
                self.failure = (
                    f'genome {index} episode {episode.episode} of generation {self.scheduler.generation} evaluated '
                    f'differently: worker {first[1]} gave E1 + E2 = {first[0].e1 + first[0].e2!r}, worker {worker_id} '
                    f'gave {episode.e1 + episode.e2!r} ({difference}); stopped after generation '
                    f'{self.evolution.ga.generation}'
                )
                return
            self.checked += 1
            episode, worker_id = first
        self.scheduler.done(unit)
        self._episode_results.setdefault(index, {})[int(episode.episode)] = (episode, worker_id)
        if len(self._episode_results[index]) == self.episodes:
            completed = self._genome_complete(index)
            if completed is not None:
                self.completed(completed)

    def _genome_complete(self, index: int) -> CompletedGeneration | None:
        """Every episode of genome ``index`` is known: give the GA its fitness (the record is built later)."""
        assert self.evolution.batch is not None
        known = self._episode_results.pop(index)
        episodes = [known[e][0] for e in range(self.episodes)]
        # who simulated them (a reused episode: who simulated its source), in episode order
        workers = list(dict.fromkeys(w for e in range(self.episodes) for w in known[e][1].split(',')))
        evaluated = Evaluated(
            self.scheduler.generation, index, self.evolution.batch[index], episodes, ','.join(workers)
        )
        simulated = [(e, list(known[e][0].row_usage), known[e]) for e in range(self.episodes) if not known[e][0].reused]
        usage = summed_row_usage(episodes).tolist()
        return self.evolution.report(index, fitness_sum(episodes), usage, evaluated, simulated)

    def _retry(self, result: Any, episodes: list[int], worker_id: str) -> None:
        """An error answer is the worker's problem, not the genome's: evaluate it again elsewhere."""
        reason = f'{status_name(result.status)}: {result.error}'
        self.events.worker_event(worker_id, WorkerEvent.ERROR_RESULT, f'genome {result.index}: {reason}; retried')
        if result.status == Fitness.STATUS_UNKNOWN_RUN:  # no more work for it until it holds the run
            self.scheduler.lacks_run(worker_id)
        for episode in episodes:
            self._failed(int(result.index) * self.episodes + episode, worker_id, reason)

    def _malformed(self, worker_id: str, detail: str) -> None:
        # anyone on the domain can send one under any worker's id (unsigned runs): it counts against no
        # genome, and the request stays open for its worker (whose answer may still come) until its timeout
        self.events.worker_event(worker_id, WorkerEvent.MALFORMED, f'{detail}; ignored, the request stays open')

    def _failed(self, unit: int, worker_id: str, reason: str) -> None:
        attempts = self.scheduler.failed(unit, worker_id, reason)
        if len(attempts) >= self.max_attempts and not self.failure:
            tries = '; '.join(f'{a.worker_id}: {a.reason}' for a in attempts)
            index, episode = divmod(unit, self.episodes)
            self.failure = (
                f'genome {index} of generation {self.scheduler.generation} failed {len(attempts)} times '
                f'(max_attempts, episode {episode}) [{tries}]; stopped after generation '
                f'{self.evolution.ga.generation}{self.resume_hint}'
            )
