"""``ros2 run ebts_ga coordinator``: a whole evolution over ROS 2 workers, recorded to MCAP.

The coordinator publishes the run's parameters (latched), waits for workers,
hands each generation's genomes to them (ebts_ga.scheduler), checks their
answers (ebts_ga.answer_intake), drives the simple GA with their fitness
(ebts_ga.evolution), records every generation to the run's bag and
checkpoint (ebts_ga.generation_recording), publishes generation statistics
and the best table (latched), and at the end writes the best table, its
rules and the fitness plot into the run directory, whose path it prints on
stdout.

This node is the ROS wiring of those pieces: its parameters are resolved by
ebts_ga.coordinator_settings, its messages built by ebts_ga.ros.convert.
Parameters (``--ros-args -p name:=value`` or ``--params-file``): see
``ros2 run ebts_ga coordinator --help``.
"""

from __future__ import annotations

import secrets
import sys
import threading
import time
from typing import Any

import numpy as np
from builtin_interfaces.msg import Time
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.serialization import deserialize_message, serialize_message

from ebts_msgs.msg import BehaviorTable as BehaviorTableMsg
from ebts_msgs.msg import (
    EvaluationRequest,
    EvaluationResult,
    GenerationStats,
    Individual,
    RunInfo,
    WorkerEvent,
    WorkerStatus,
)

from ..answer_intake import AnswerIntake
from ..answers import AnswerShape
from ..cli import fail, progress_bar
from ..coordinator_settings import PARAMETERS, resolve_coordinator_settings
from ..evolution import CompletedGeneration, Evolution, Simulated
from ..generation_recording import GenerationRecorder
from ..local_workers import LocalWorkerError, LocalWorkers, worker_executable
from ..ros import dds_profile
from ..ros import interfaces as ifc
from ..ros.convert import bits_from_msg, request_msg, run_info_msg, worker_event_msg
from ..ros.node_main import node_main
from ..ros.parameters import declare_and_read, usage_text
from ..ros.recorded_qos import recorded_qos
from ..ros.signing import Signer
from ..run_config import SettingsError
from ..run_key import RunKeyError, key_id, load_key
from ..run_store import RunStore, RunStoreError
from ..scheduler import Scheduler
from ..write_errors import is_storage_error, storage_message

RECORDED = (ifc.RUN_INFO, ifc.INDIVIDUALS, ifc.GENERATIONS, ifc.BEST_TABLE, ifc.WORKER_EVENTS)
WARNED_EVENTS = (
    WorkerEvent.LOST,
    WorkerEvent.LATE_RESULT,
    WorkerEvent.ERROR_RESULT,
    WorkerEvent.EXITED,
    WorkerEvent.MALFORMED,
    WorkerEvent.REFUSED,
)
FORGED_RECORDED = 1000  # forged messages recorded as events per session; a flood is counted, not recorded
FAILED_STATUS = 4  # exit status of a run stopped because a genome could not be evaluated
CANNOT_WRITE_STATUS = 5  # exit status of a run stopped by its storage (full, failing, read-only, over quota)


class Coordinator(Node):
    """Runs one evolution (new or resumed) to its end."""

    def __init__(self, stop: threading.Event):
        super().__init__('ebts_coordinator')
        self._stop = stop
        config, self.options = resolve_coordinator_settings(declare_and_read(self, PARAMETERS))
        o = self.options
        executable = worker_executable() if o.local_workers > 0 else ''  # before anything is written
        key = load_key(o.auth_key_file)
        self.store = RunStore.resume(o.resume) if config is None else RunStore.create(o.output_dir, config)
        self.config = self.store.config
        self.run_id = self.config.run_id
        self.evolution = Evolution(
            self.store, skip=o.skip_evaluations, recorded=_recorded_simulations(self.store) if o.resume else ()
        )
        shape = AnswerShape.of(self.config)
        self.cannot_write = ''  # why the run stopped writing (a full disk, say): nothing more is written
        self.signer = Signer(key)
        self.forged_count = 0  # forged messages seen this session
        self._events_told: set[tuple[str, str]] = set()  # (worker, why) already logged and recorded once
        self._last_beat: dict[str, tuple[int, int]] = {}  # worker -> stamp of its newest signed heartbeat
        self.physics = self.store.physics()  # the run's physics fingerprint, once a first worker brought one
        self._waiting_for_checker = False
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
        self.intake = AnswerIntake(
            self.run_id,
            shape,
            self.scheduler,
            self.evolution,
            self,
            self._generation_complete,
            refusal=self.signer.refusal,
            max_attempts=o.max_attempts,
            verify_fraction=o.verify_fraction,
            resume_hint=f', resume with -p resume:={self.store.directory}',
        )
        types = (
            (ifc.RUN_INFO, RunInfo),
            (ifc.GENERATIONS, GenerationStats),
            (ifc.BEST_TABLE, BehaviorTableMsg),
            (ifc.INDIVIDUALS, Individual),
            (ifc.WORKER_EVENTS, WorkerEvent),
        )
        self._recorded_pubs = {t.name: self.create_publisher(kind, t.name, t.qos) for t, kind in types}
        self.pub_requests = self.create_publisher(EvaluationRequest, ifc.REQUESTS.name, ifc.REQUESTS.qos)
        self.create_subscription(WorkerStatus, ifc.WORKERS.name, self._on_heartbeat, ifc.WORKERS.qos)
        # the recording this answer may free a core for goes on in run()'s loop
        self.create_subscription(EvaluationResult, ifc.RESULTS.name, self.intake.take, ifc.RESULTS.qos)
        self._emit(ifc.RUN_INFO.name, self.signer.sign(run_info_msg(self.config, self._stamp())))
        self.bag.flush()
        self._started_work = False
        self.started = time.monotonic()
        ga = self.evolution.ga
        self.progress = progress_bar(
            self.config.generations, self.run_id, 'gen', shown=bool(o.progress), initial=ga.generation + 1
        )
        self.recorder = GenerationRecorder(
            self.config,
            self.evolution,
            self._emit,
            self.bag.flush,
            sign=self.signer.sign,
            workers=lambda: len(self.scheduler.alive_workers()),
            progress=self.progress,
        )
        self.local = LocalWorkers(
            o.local_workers, self.run_id, self.store.directory / 'workers', executable, o.auth_key_file
        )
        for worker_id, proc in self.local.procs:
            self.worker_event(worker_id, WorkerEvent.SPAWNED, f'pid {proc.pid}')
        self.get_logger().info(
            f'run {self.run_id} in {self.store.directory}: {self.config.task}, '
            f'{self.config.agents} agents, generations {ga.generation + 1}..'
            f'{self.config.generations - 1}, {o.local_workers} local workers, '
            + (f'traffic signed with key {key_id(key)}' if key is not None else 'traffic unsigned')
        )
        if key is None and not dds_profile.loopback_only():
            self.get_logger().warning(
                'the loopback-only DDS profile is off and no auth_key_file is set: any process that reaches '
                'this ROS domain can forge results (make a key with `ros2 run ebts_ga keygen`)'
            )

    @property
    def failure(self) -> str:
        """Why the run stops ('' while it goes on): a genome no worker could evaluate, or two that disagree."""
        return self.intake.failure

    def _stamp(self) -> Time:
        return self.get_clock().now().to_msg()

    def _emit(self, topic: str, msg: Any) -> None:
        """Record a message and publish it, serialized once for both."""
        data = serialize_message(msg)
        self.bag.write_serialized(topic, data)
        self._recorded_pubs[topic].publish(data)

    # -- worker events (answer_intake.Events) ---------------------------------------------
    def worker_event(self, worker_id: str, kind: int, detail: str = '') -> None:
        """Record a worker event (and log the warning-worthy ones)."""
        self._emit(ifc.WORKER_EVENTS.name, worker_event_msg(self.run_id, worker_id, kind, detail, self._stamp()))
        if kind in WARNED_EVENTS:
            self.get_logger().warning(f'worker {worker_id}: {detail}')

    def _event_once(self, worker_id: str, kind: int, detail: str) -> None:
        """Record (and log) an event about a worker's standing only the first time it happens."""
        if (worker_id, detail) not in self._events_told:
            self._events_told.add((worker_id, detail))
            self.worker_event(worker_id, kind, detail)
            if kind == WorkerEvent.FORGED:
                self.get_logger().warning(f'worker {worker_id}: {detail}')

    def forged(self, worker_id: str, detail: str) -> None:
        """A forged message: recorded (the first FORGED_RECORDED of a session), logged once per worker."""
        self.forged_count += 1
        if self.forged_count <= FORGED_RECORDED:
            self.worker_event(worker_id, WorkerEvent.FORGED, detail)
        elif self.forged_count == FORGED_RECORDED + 1:
            more = f'more than {FORGED_RECORDED} forged messages: no more recorded'
            self.worker_event(worker_id, WorkerEvent.FORGED, more)
        if (worker_id, 'forged') not in self._events_told:
            self._events_told.add((worker_id, 'forged'))
            self.get_logger().warning(f'messages claiming to be from worker {worker_id} are forged: {detail}')

    # -- callbacks ------------------------------------------------------------------------
    def _on_heartbeat(self, msg: WorkerStatus) -> None:
        why = self.signer.refusal(msg)
        if why:
            self._event_once(msg.worker_id, WorkerEvent.FORGED, f'its heartbeats are {why}; it gets no work')
            return
        if self.signer.enabled:  # a signed heartbeat replayed later must not keep a dead worker alive
            stamp = (msg.stamp.sec, msg.stamp.nanosec)
            if stamp <= self._last_beat.get(msg.worker_id, (-1, 0)):
                return
            self._last_beat[msg.worker_id] = stamp
        holds = self.run_id in msg.runs and self._physics_fits(msg)
        news = self.scheduler.heartbeat(msg.worker_id, holds, time.monotonic())
        if news == 'joined':
            self.worker_event(msg.worker_id, WorkerEvent.JOINED, f'{msg.hostname} pid {msg.pid}')
        elif news == 'returned':
            self.worker_event(msg.worker_id, WorkerEvent.RETURNED, 'heartbeats again')

    def _physics_fits(self, msg: WorkerStatus) -> bool:
        """Whether the worker's physics fingerprint for this run is the run's (the first one heard is adopted)."""
        runs, prints = list(msg.runs), list(msg.fingerprints)
        fingerprint = prints[runs.index(self.run_id)] if len(prints) == len(runs) else ''
        if not fingerprint:
            self._event_once(msg.worker_id, WorkerEvent.REFUSED, 'it sends no physics fingerprint; it gets no work')
            return False
        if self.physics is None:
            self.physics = fingerprint
            self.store.adopt_physics(fingerprint, msg.worker_id)
            self.worker_event(msg.worker_id, WorkerEvent.PHYSICS, fingerprint)
            self.get_logger().info(f'physics fingerprint of the run: {fingerprint} (from worker {msg.worker_id})')
        if fingerprint != self.physics:
            self._event_once(
                msg.worker_id,
                WorkerEvent.REFUSED,
                f'its physics fingerprint {fingerprint} differs from the run\'s {self.physics}; it gets no work',
            )
            return False
        return True

    # -- generations ----------------------------------------------------------------------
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
        requests = [
            serialize_message(
                self.signer.sign(
                    request_msg(
                        self.run_id,
                        a.worker_id,
                        a.request_id,
                        a.generation,
                        self.intake.episodes_by_genome(a.indices),
                        batch,
                    )
                )
            )
            for a in self.scheduler.assign(now)
        ]
        # All made before any is sent: the first request wakes its worker, which then competes for a core
        # with this process, and on two cores the next request waited for it by milliseconds.
        for data in requests:
            self.pub_requests.publish(data)
        return completed

    def _may_record(self) -> bool:
        return self.recorder.may_record(len(self.scheduler.busy_workers()))

    def _tick(self) -> None:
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
        if self._may_record():  # one step, so that an answer waits for one step at most
            self.recorder.step()
        lone = self.intake.awaiting_check and len(self.scheduler.alive_workers()) < 2
        if lone and not self._waiting_for_checker:
            self.get_logger().warning('evaluations to repeat wait for a second worker (verify_fraction)')
        self._waiting_for_checker = lone

    def _ready(self, now: float) -> bool:
        """Work starts once min_workers and every local worker hold the run (after worker_wait: anyone)."""
        if not self._started_work:
            local = {worker_id for worker_id, _ in self.local.procs}
            self._started_work = self.scheduler.ready(
                local, self.options.min_workers, now - self.started > self.options.worker_wait
            )
        return self._started_work

    def run(self) -> int:
        """Spin until the run is complete or a stop signal comes; returns the exit status."""
        waiting_since = time.monotonic()
        executor = SingleThreadedExecutor()
        executor.add_node(self)
        status = 0
        try:
            while not self.evolution.done and not self._stop.is_set() and not self.failure:
                # callbacks wake it at once; 0.1 s bounds timeout checks; no wait between recording steps
                executor.spin_once(timeout_sec=0.0 if self._may_record() else 0.1)
                self._tick()
                if not self.scheduler.alive_workers():
                    if time.monotonic() - waiting_since > self.options.worker_wait:
                        self.get_logger().error(
                            f'no worker for {self.options.worker_wait:.0f} s; giving up '
                            '(start workers with `ros2 run ebts_sim worker`)'
                        )
                        status = 3
                        break
                else:
                    waiting_since = time.monotonic()
        except OSError as exc:
            self._storage_failed(exc)
        finally:
            executor.remove_node(self)
            self.finish()
        if self._stop.is_set() and not self.evolution.done:
            self.get_logger().info(
                f'interrupted after generation {self.evolution.ga.generation}; '
                f'resume with -p resume:={self.store.directory}'
            )
        return status

    def finish(self) -> None:
        """Record what is complete, write the outputs, close the bag, stop the local workers.

        Once a write has failed for want of storage nothing more is written: the bag stays cut
        where it was, readable up to there, and the checkpoint is the last complete generation's.
        """
        try:
            if not self.cannot_write:
                self.recorder.record_all()  # before the outputs: what the bag holds is what they show
        except OSError as exc:
            self._storage_failed(exc)
        self.progress.close()
        if self.options.verify_fraction > 0:
            self.get_logger().info(f'{self.intake.checked} evaluations repeated on a second worker: all identical')
        if self.forged_count:
            self.get_logger().warning(f'{self.forged_count} forged messages ignored')
        self.local.stop()
        try:
            if not self.cannot_write:
                self.evolution.write_outputs()
                self.bag.close()
        except OSError as exc:
            self._storage_failed(exc)

    def _storage_failed(self, exc: OSError) -> None:
        if not is_storage_error(exc):
            raise exc
        self.cannot_write = self.cannot_write or storage_message(exc)


def _recorded_simulations(store: RunStore) -> list[Simulated]:
    """The simulated episodes earlier sessions of a resumed run recorded, to refill the skipping archives."""
    out = []
    rows = store.config.spec.rows
    for m in store.recorded(ifc.INDIVIDUALS.name):
        try:
            individual = deserialize_message(m.data, Individual)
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


def _run(stop: threading.Event) -> int:
    node = Coordinator(stop)
    try:
        status = node.run()
        if node.cannot_write:
            resume = f'ros2 run ebts_ga coordinator --ros-args -p resume:={node.store.directory}'
            return fail('coordinator', f'{node.cannot_write}; the run is resumable: {resume}', CANNOT_WRITE_STATUS)
        if node.failure:
            return fail('coordinator', node.failure, FAILED_STATUS)
        if status == 0:  # finished, or interrupted cleanly (resumable)
            print(node.store.directory.resolve(), flush=True)
        return status
    finally:
        node.destroy_node()


def main(args: list[str] | None = None) -> int:
    """Entry point of ``ros2 run ebts_ga coordinator``."""
    usage = usage_text(
        'ebts_ga coordinator',
        'Runs an EBTS evolution over ROS 2 simulator workers and records it to <output_dir>/<run id>.',
        PARAMETERS,
    )
    return node_main(
        'coordinator',
        usage,
        args,
        _run,
        (SettingsError, RunKeyError, RunStoreError, LocalWorkerError, ValueError, RuntimeError),
    )


if __name__ == '__main__':
    sys.exit(main())
