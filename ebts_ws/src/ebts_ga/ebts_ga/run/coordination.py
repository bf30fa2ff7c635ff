"""Everything the coordinator node does but ROS: one evolution (new or resumed) from its settings to its end.

:class:`Coordination` opens the run directory (ebts_ga.run.store), starts the
local workers, admits workers (ebts_ga.run.worker_admission), hands each
generation's episodes to them (ebts_ga.run.scheduler), takes their answers
(ebts_ga.run.answer_intake), drives the GA (ebts_ga.run.evolution) and records each
generation (ebts_ga.run.generation_recording). The node gives it ROS:
``serialize`` and ``read_individual`` (rclpy's CDR), ``publish(topic,
bytes)``, its clock and its logger; it calls :meth:`~Coordination.heartbeat`,
:meth:`~Coordination.answer` and :meth:`~Coordination.tick` from its loop.
"""

from __future__ import annotations

import secrets
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from ebts_msgs.msg import WorkerEvent

from ..cli import progress_bar
from ..ros import interfaces as ifc
from ..ros.convert import bits_from_msg, request_msg, run_info_msg, worker_event_msg
from ..ros.recorded_qos import recorded_qos
from ..write_errors import is_storage_error, storage_message
from .answer_intake import AnswerIntake
from .answers import AnswerShape
from .config import RunConfig
from .evolution import CompletedGeneration, Evolution, Simulated
from .generation_recording import GenerationRecorder
from .local_workers import LocalWorkers, worker_executable
from .scheduler import Scheduler
from .settings import CoordinatorOptions
from .store import RunStore
from .worker_admission import WorkerAdmission

RECORDED = (ifc.RUN_INFO, ifc.INDIVIDUALS, ifc.GENERATIONS, ifc.BEST_TABLE, ifc.WORKER_EVENTS)
WARNED_EVENTS = (
    WorkerEvent.LOST,
    WorkerEvent.LATE_RESULT,
    WorkerEvent.ERROR_RESULT,
    WorkerEvent.EXITED,
    WorkerEvent.MALFORMED,
    WorkerEvent.REFUSED,
)


class Coordination:
    """One run's coordination: workers, generations, answers and records."""

    def __init__(
        self,
        config: RunConfig | None,
        options: CoordinatorOptions,
        signer: Any,
        serialize: Callable[[Any], bytes],
        publish: Callable[[str, bytes], None],
        stamp: Callable[[], Any],
        logger: Any,
        read_individual: Callable[[bytes], Any],
    ):
        """``signer``: signs and checks messages (ebts_ga.ros.signing.Signer); ``stamp``: the node's clock now."""
        o = self.options = options
        executable = worker_executable() if o.local_workers > 0 else ''  # before anything is written
        self.store = RunStore.resume(o.resume) if config is None else RunStore.create(o.output_dir, config)
        self.config = self.store.config
        self.run_id = self.config.run_id
        self.serialize, self.publish, self.stamp, self.logger = serialize, publish, stamp, logger
        recorded = recorded_simulations(self.store, read_individual) if o.resume else ()
        self.evolution = Evolution(self.store, skip=o.skip_evaluations, recorded=recorded)
        shape = AnswerShape.of(self.config)
        self.cannot_write = ''  # why the run stopped writing (a full disk, say): nothing more is written
        self.bag = self.store.bag
        for topic in RECORDED:
            self.bag.add_topic(topic.name, topic.type_name, recorded_qos(topic.qos))
        self.scheduler = Scheduler(
            heartbeat_timeout=o.heartbeat_timeout,
            request_timeout=o.request_timeout,
            max_batch=o.max_batch * shape.episodes,  # units are episodes; max_batch counts genomes
            first_request_id=secrets.randbelow(1 << 40) + 1,
            row=shape.episodes,
            share_by_speed=o.share_by_speed,
        )
        self.signer = signer
        self.admission = WorkerAdmission(
            self.run_id,
            self.scheduler,
            self.store,
            self.worker_event,
            logger.warning,
            logger.info,
            refusal=signer.refusal,
            signed=signer.enabled,
        )
        self.intake = AnswerIntake(
            self.run_id,
            shape,
            self.scheduler,
            self.evolution,
            self,
            self._generation_complete,
            refusal=signer.refusal,
            max_attempts=o.max_attempts,
            verify_fraction=o.verify_fraction,
            resume_hint=f', resume with -p resume:={self.store.directory}',
        )
        self.emit(ifc.RUN_INFO.name, signer.sign(run_info_msg(self.config, stamp())))
        self.bag.flush()
        self._started_work = False
        self._waiting_for_checker = False
        self.started = time.monotonic()
        ga = self.evolution.ga
        self.progress = progress_bar(
            self.config.generations, self.run_id, 'gen', shown=bool(o.progress), initial=ga.generation + 1
        )
        self.recorder = GenerationRecorder(
            self.config,
            self.evolution,
            self.emit,
            self.bag.flush,
            sign=signer.sign,
            workers=lambda: len(self.scheduler.alive_workers()),
            progress=self.progress,
        )
        self.local = LocalWorkers(
            o.local_workers, self.run_id, self.store.directory / 'workers', executable, o.auth_key_file
        )
        for worker_id, proc in self.local.procs:
            self.worker_event(worker_id, WorkerEvent.SPAWNED, f'pid {proc.pid}')

    @property
    def failure(self) -> str:
        """Why the run stops ('' while it goes on): a genome no worker could evaluate, or two that disagree."""
        return self.intake.failure

    def emit(self, topic: str, msg: Any) -> None:
        """Record a message and publish it, serialized once for both."""
        data = self.serialize(msg)
        self.bag.write_serialized(topic, data)
        self.publish(topic, data)

    # -- answer_intake.Events ---------------------------------------------------------------
    def worker_event(self, worker_id: str, kind: int, detail: str = '') -> None:
        """Record a worker event (and log the warning-worthy ones)."""
        self.emit(ifc.WORKER_EVENTS.name, worker_event_msg(self.run_id, worker_id, kind, detail, self.stamp()))
        if kind in WARNED_EVENTS:
            self.logger.warning(f'worker {worker_id}: {detail}')

    def forged(self, worker_id: str, detail: str) -> None:
        """A message under a worker's id whose signature does not verify."""
        self.admission.forged(worker_id, detail)

    # -- what the node hears ---------------------------------------------------------------
    def heartbeat(self, msg: Any) -> None:
        """A WorkerStatus."""
        self.admission.heartbeat(msg, time.monotonic())

    def answer(self, msg: Any) -> None:
        """An EvaluationResult (the recording it may free a core for goes on in :meth:`tick`)."""
        self.intake.take(msg)

    # -- generations -----------------------------------------------------------------------
    def _generation_complete(self, done: CompletedGeneration) -> None:
        later = self._dispatch(time.monotonic())  # workers start on the next generation before this one is written
        self.recorder.add([done, *later])

    def _dispatch(self, now: float) -> list[CompletedGeneration]:
        """Start the next generation if none is in flight, and send work to idle workers.

        A generation whose every episode reuses an archived one completes here,
        and the next one starts: those completed are returned, to be recorded.
        """
        completed: list[CompletedGeneration] = []
        while not self.evolution.done:
            plan = self.evolution.start_batch()
            if plan is None:
                break  # a generation is in flight
            done = self.intake.start_generation(self.evolution.next_generation, plan)
            if done is None:
                break  # some episodes must be simulated
            completed.append(done)
        batch = self.evolution.batch
        if batch is None:
            return completed  # the run's last generation is complete
        work = self.intake.episodes_by_genome
        serialized = [
            self.serialize(
                self.signer.sign(
                    request_msg(self.run_id, a.worker_id, a.request_id, a.generation, work(a.indices), batch)
                )
            )
            for a in self.scheduler.assign(now)
        ]
        # All made before any is sent: the first request wakes its worker, which then competes for a core
        # with this process, and on two cores the next request waited for it by milliseconds.
        for data in serialized:
            self.publish(ifc.REQUESTS.name, data)
        return completed

    def may_record(self) -> bool:
        """Whether the loop should take a recording step rather than wait (see GenerationRecorder.may_record)."""
        return self.recorder.may_record(len(self.scheduler.busy_workers()))

    def tick(self) -> None:
        """Timeouts, exited local workers, dispatch once ready, one recording step (an answer waits one at most)."""
        now = time.monotonic()
        events = self.scheduler.expire_overdue(now)
        for worker_id in events.lost:
            timeout = self.scheduler.heartbeat_timeout
            self.worker_event(worker_id, WorkerEvent.LOST, f'no heartbeat for {timeout:.1f} s; its work is re-assigned')
        for a in events.timed_out:
            self.worker_event(a.worker_id, WorkerEvent.LOST, f'request {a.request_id} unanswered; re-assigned')
        for worker_id, code in self.local.exited():
            self.worker_event(worker_id, WorkerEvent.EXITED, f'local worker exited with status {code}')
        if not self.evolution.done and self._ready(now):
            self.recorder.add(self._dispatch(now))
        if self.may_record():
            self.recorder.step()
        lone = self.intake.awaiting_check and len(self.scheduler.alive_workers()) < 2
        if lone and not self._waiting_for_checker:
            self.logger.warning('evaluations to repeat wait for a second worker (verify_fraction)')
        self._waiting_for_checker = lone

    def _ready(self, now: float) -> bool:
        """Work starts once min_workers and every local worker hold the run (after worker_wait: anyone)."""
        if not self._started_work:
            local = {worker_id for worker_id, _ in self.local.procs}
            self._started_work = self.scheduler.ready(
                local, self.options.min_workers, now - self.started > self.options.worker_wait
            )
        return self._started_work

    def finish(self) -> None:
        """Record what is complete, write the outputs, close the bag, stop the local workers.

        Once a write has failed for want of storage nothing more is written: the bag stays cut
        where it was, readable up to there, and the checkpoint is the last complete generation's.
        """
        try:
            if not self.cannot_write:
                self.recorder.record_all()  # before the outputs: what the bag holds is what they show
        except OSError as exc:
            self.storage_failed(exc)
        self.progress.close()
        if self.options.verify_fraction > 0:
            self.logger.info(f'{self.intake.checked} evaluations repeated on a second worker: all identical')
        if self.admission.forged_count:
            self.logger.warning(f'{self.admission.forged_count} forged messages ignored')
        self.local.interrupt()  # they end while the outputs are written: their 0.8 s or so of exit overlaps it
        try:
            if not self.cannot_write:
                self.evolution.write_outputs()
                self.bag.close()
        except OSError as exc:
            self.storage_failed(exc)
        finally:
            self.local.stop()

    def storage_failed(self, exc: OSError) -> None:
        """A write failed: for want of storage the run stops writing (anything else is raised again)."""
        if not is_storage_error(exc):
            raise exc
        self.cannot_write = self.cannot_write or storage_message(exc)


def recorded_simulations(store: RunStore, read_individual: Callable[[bytes], Any]) -> list[Simulated]:
    """The simulated episodes earlier sessions of a resumed run recorded, to refill the skipping archives."""
    out = []
    rows = store.config.spec.rows
    for m in store.recorded(ifc.INDIVIDUALS.name):
        try:
            individual = read_individual(m.data)
        except Exception:  # noqa: BLE001 -- a record of an older message layout: those are simulated again
            continue
        bits = bits_from_msg(individual.bits).astype(np.uint8)
        for e in individual.episodes:
            if not e.reused and len(e.row_usage) == rows:  # older records lack an episode's row usage
                payload = (e, individual.worker_id)
                out.append(
                    Simulated(individual.generation, individual.index, e.episode, bits, list(e.row_usage), payload)
                )
    return out
