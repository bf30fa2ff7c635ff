"""``ros2 run ebts_ga coordinator``: a whole evolution over ROS 2 workers, recorded to MCAP.

The coordinator publishes the run's parameters (latched), waits for workers,
hands each generation's genomes to them (see ebts_ga.scheduler), drives the
simple GA with their fitness (ebts_ga.evolution), records every generation to
the run's bag and checkpoint, publishes generation statistics and the best
table (latched), and at the end writes the best table, its rules and the
fitness plot into the run directory, whose path it prints on stdout.

This node is wiring: its parameters are resolved by
ebts_ga.coordinator_settings, its messages built by ebts_ga.ros.convert.
Parameters (``--ros-args -p name:=value`` or ``--params-file``): see
``ros2 run ebts_ga coordinator --help``.
"""

from __future__ import annotations

import hashlib
import secrets
import sys
import threading
import time
from collections.abc import Iterator
from typing import Any, NamedTuple

import numpy as np
import numpy.typing as npt
from builtin_interfaces.msg import Time
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.publisher import Publisher
from rclpy.serialization import deserialize_message, serialize_message

from ebts_msgs.msg import BehaviorTable as BehaviorTableMsg
from ebts_msgs.msg import (
    EpisodeResult,
    EvaluationRequest,
    EvaluationResult,
    Fitness,
    GenerationStats,
    Individual,
    RunInfo,
    WorkerEvent,
    WorkerStatus,
)

from ..answers import (
    AnswerShape,
    MalformedAnswerError,
    check_results,
    episode_difference,
    status_name,
)
from ..cli import fail, progress_bar
from ..coordinator_settings import PARAMETERS, resolve_coordinator_settings
from ..core.evaluation_archive import BatchPlan
from ..core.tasks.scoring import fitness_sum
from ..evolution import CompletedGeneration, Evolution, Simulated
from ..local_workers import LocalWorkerError, LocalWorkers, worker_executable
from ..recording.bag_writer import BagWriter
from ..ros import dds_profile
from ..ros import interfaces as ifc
from ..ros.convert import (
    bits_from_msg,
    individual_msg,
    request_msg,
    reused_episode_msg,
    run_info_msg,
    stats_msg,
    summed_row_usage,
    table_msg,
    worker_event_msg,
)
from ..ros.node_main import node_main
from ..ros.parameters import declare_and_read, usage_text
from ..ros.recorded_qos import recorded_qos
from ..ros.signing import Signer
from ..run_config import SettingsError
from ..run_key import RunKeyError, key_id, load_key
from ..run_store import RunStore, RunStoreError
from ..scheduler import Scheduler, by_genome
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
RECORD_STEP_INDIVIDUALS = 5  # Individual messages per recording step (about 1 ms; see _record_when_free)
_DONE = object()  # what a finished recording's next step gives


class Evaluated(NamedTuple):
    """A genome whose every episode is known; its Individual message is built when it is recorded."""

    generation: int
    genome_index: int
    bits: npt.NDArray[np.uint8]
    episodes: list[EpisodeResult]  # in episode order, simulated or reused
    workers: str  # who simulated them, comma-separated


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
        self.readings = self.config.params().readings()  # what the best table says it was evolved under
        self.run_id = self.config.run_id
        self.evolution = Evolution(
            self.store, skip=o.skip_evaluations, recorded=_recorded_simulations(self.store) if o.resume else ()
        )
        self.shape = AnswerShape.of(self.config)
        self.episodes = self.shape.episodes
        self.failure = ''  # why the run stops: a genome no worker could evaluate, or two that disagree
        self.cannot_write = ''  # why the run stopped writing (a full disk, say): nothing more is written
        self.signer = Signer(key)
        self.forged = 0  # forged messages seen this session
        self._events_told: set[tuple[str, str]] = set()  # (worker, why) already logged and recorded once
        self._last_beat: dict[str, tuple[int, int]] = {}  # worker -> stamp of its newest signed heartbeat
        self.physics = self.store.physics()  # the run's physics fingerprint, once a first worker brought one
        # Work is shared out by episode: unit u is episode u % episodes of genome u // episodes.
        self._episode_results: dict[
            int, dict[int, tuple[EpisodeResult, str]]
        ] = {}  # genome -> episode -> (outcome, workers)
        self._first_answers: dict[int, tuple[EpisodeResult, str]] = {}  # unit -> its evaluation awaiting a check
        self.checked = 0  # evaluations repeated on a second worker, all identical
        self._waiting_for_checker = False
        self.bag: BagWriter = self.store.bag
        for topic in RECORDED:
            self.bag.add_topic(topic.name, topic.type_name, recorded_qos(topic.qos))
        self.scheduler = Scheduler(
            heartbeat_timeout=o.heartbeat_timeout,
            request_timeout=o.request_timeout,
            max_batch=o.max_batch * self.episodes,  # units are episodes; max_batch counts genomes
            first_request_id=secrets.randbelow(1 << 40) + 1,
            row=self.episodes,
            share_by_speed=o.share_by_speed,
        )
        self.pub_run = self.create_publisher(RunInfo, ifc.RUN_INFO.name, ifc.RUN_INFO.qos)
        self.pub_requests = self.create_publisher(EvaluationRequest, ifc.REQUESTS.name, ifc.REQUESTS.qos)
        self.pub_stats = self.create_publisher(GenerationStats, ifc.GENERATIONS.name, ifc.GENERATIONS.qos)
        self.pub_best = self.create_publisher(BehaviorTableMsg, ifc.BEST_TABLE.name, ifc.BEST_TABLE.qos)
        self.pub_individuals = self.create_publisher(Individual, ifc.INDIVIDUALS.name, ifc.INDIVIDUALS.qos)
        self.pub_events = self.create_publisher(WorkerEvent, ifc.WORKER_EVENTS.name, ifc.WORKER_EVENTS.qos)
        self.create_subscription(WorkerStatus, ifc.WORKERS.name, self._on_heartbeat, ifc.WORKERS.qos)
        self.create_subscription(EvaluationResult, ifc.RESULTS.name, self._on_result, ifc.RESULTS.qos)
        self._emit(self.pub_run, ifc.RUN_INFO.name, self.signer.sign(run_info_msg(self.config, self._stamp())))
        self.bag.flush()
        self._started_work = False
        self._unrecorded: list[CompletedGeneration] = []  # complete, not yet recorded (see _record_when_free)
        self._recording: Iterator[None] | None = None  # the steps left of the generation being recorded
        self.started = time.monotonic()
        ga = self.evolution.ga
        self.progress = progress_bar(
            self.config.generations, self.run_id, 'gen', shown=bool(o.progress), initial=ga.generation + 1
        )
        self.local = LocalWorkers(
            o.local_workers, self.run_id, self.store.directory / 'workers', executable, o.auth_key_file
        )
        for worker_id, proc in self.local.procs:
            self._event(worker_id, WorkerEvent.SPAWNED, f'pid {proc.pid}')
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

    def _stamp(self) -> Time:
        return self.get_clock().now().to_msg()

    def _emit(self, publisher: Publisher, topic: str, msg: Any) -> None:
        """Record a message and publish it, serialized once for both."""
        data = serialize_message(msg)
        self.bag.write_serialized(topic, data)
        publisher.publish(data)

    # -- callbacks ------------------------------------------------------------------------
    def _event(self, worker_id: str, kind: int, detail: str = '') -> None:
        self._emit(
            self.pub_events,
            ifc.WORKER_EVENTS.name,
            worker_event_msg(self.run_id, worker_id, kind, detail, self._stamp()),
        )
        if kind in WARNED_EVENTS:
            self.get_logger().warning(f'worker {worker_id}: {detail}')

    def _event_once(self, worker_id: str, kind: int, detail: str) -> None:
        """Record (and log) an event about a worker's standing only the first time it happens."""
        if (worker_id, detail) not in self._events_told:
            self._events_told.add((worker_id, detail))
            self._event(worker_id, kind, detail)
            if kind == WorkerEvent.FORGED:
                self.get_logger().warning(f'worker {worker_id}: {detail}')

    def _forged(self, worker_id: str, detail: str) -> None:
        self.forged += 1
        if self.forged <= FORGED_RECORDED:
            self._event(worker_id, WorkerEvent.FORGED, detail)
        elif self.forged == FORGED_RECORDED + 1:
            self._event(worker_id, WorkerEvent.FORGED, f'more than {FORGED_RECORDED} forged messages: no more recorded')
        if (worker_id, 'forged') not in self._events_told:
            self._events_told.add((worker_id, 'forged'))
            self.get_logger().warning(f'messages claiming to be from worker {worker_id} are forged: {detail}')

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
            self._event(msg.worker_id, WorkerEvent.JOINED, f'{msg.hostname} pid {msg.pid}')
        elif news == 'returned':
            self._event(msg.worker_id, WorkerEvent.RETURNED, 'heartbeats again')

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
            self._event(msg.worker_id, WorkerEvent.PHYSICS, fingerprint)
            self.get_logger().info(f'physics fingerprint of the run: {fingerprint} (from worker {msg.worker_id})')
        if fingerprint != self.physics:
            self._event_once(
                msg.worker_id,
                WorkerEvent.REFUSED,
                f'its physics fingerprint {fingerprint} differs from the run\'s {self.physics}; it gets no work',
            )
            return False
        return True

    def _on_result(self, msg: EvaluationResult) -> None:
        self._take_result(msg)  # the recording this answer may free a core for goes on in run()'s loop

    def _take_result(self, msg: EvaluationResult) -> None:
        if self.evolution.batch is None or self.failure:
            return
        if msg.run_id != self.run_id and msg.request_id not in self.scheduler.outstanding:
            return  # another run's traffic
        refusal = self.signer.refusal(msg)
        if refusal:
            self._forged(msg.worker_id, f'result for request {msg.request_id} {refusal}; ignored')
            return
        assignment = self.scheduler.awaited(msg.request_id, msg.worker_id)
        if msg.run_id != self.run_id:
            if assignment is not None:  # our request, answered under another run
                self._malformed(msg.worker_id, f'request {msg.request_id}: answered as run {msg.run_id!r}')
            return  # otherwise another run's traffic
        if assignment is None:
            why = self.scheduler.rejection(msg.request_id, msg.worker_id)
            self._event(msg.worker_id, WorkerEvent.MALFORMED if why.malformed else WorkerEvent.LATE_RESULT, why.detail)
            return
        work = self._episodes_by_genome(assignment.indices)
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

    def _episodes_by_genome(self, units: list[int]) -> list[tuple[int, list[int]]]:
        """Units as (genome index, its episodes), genome by genome, in order."""
        return by_genome(units, self.episodes)

    def _accept(self, index: int, episode: EpisodeResult, worker_id: str) -> None:
        assert self.evolution.batch is not None
        unit = index * self.episodes + int(episode.episode)
        if self._to_check(unit):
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
                self._generation_complete(completed)

    def _genome_complete(self, index: int) -> CompletedGeneration | None:
        """Every episode of genome ``index`` is known: record it and give the GA its fitness."""
        assert self.evolution.batch is not None
        known = self._episode_results.pop(index)
        episodes = [known[e][0] for e in range(self.episodes)]
        # who simulated them (a reused episode: who simulated its source), in episode order
        workers = list(dict.fromkeys(w for e in range(self.episodes) for w in known[e][1].split(',')))
        # the message is built when the generation is recorded, after the next one is sent
        evaluated = Evaluated(
            self.scheduler.generation, index, self.evolution.batch[index], episodes, ','.join(workers)
        )
        simulated = [(e, list(known[e][0].row_usage), known[e]) for e in range(self.episodes) if not known[e][0].reused]
        usage = summed_row_usage(episodes).tolist()
        return self.evolution.report(index, fitness_sum(episodes), usage, evaluated, simulated)

    def _retry(self, result: Fitness, episodes: list[int], worker_id: str) -> None:
        """An error answer is the worker's problem, not the genome's: evaluate it again elsewhere."""
        reason = f'{status_name(result.status)}: {result.error}'
        self._event(worker_id, WorkerEvent.ERROR_RESULT, f'genome {result.index}: {reason}; retried')
        if result.status == Fitness.STATUS_UNKNOWN_RUN:  # no more work for it until it holds the run
            self.scheduler.lacks_run(worker_id)
        for episode in episodes:
            self._failed(int(result.index) * self.episodes + episode, worker_id, reason)

    def _malformed(self, worker_id: str, detail: str) -> None:
        # anyone on the domain can send one under any worker's id (unsigned runs): it counts against no
        # genome, and the request stays open for its worker (whose answer may still come) until its timeout
        self._event(worker_id, WorkerEvent.MALFORMED, f'{detail}; ignored, the request stays open')

    def _failed(self, unit: int, worker_id: str, reason: str) -> None:
        attempts = self.scheduler.failed(unit, worker_id, reason)
        if len(attempts) >= self.options.max_attempts and not self.failure:
            tries = '; '.join(f'{a.worker_id}: {a.reason}' for a in attempts)
            index, episode = divmod(unit, self.episodes)
            self.failure = (
                f'genome {index} of generation {self.scheduler.generation} failed {len(attempts)} times '
                f'(max_attempts, episode {episode}) [{tries}]; stopped after generation '
                f'{self.evolution.ga.generation}, resume with -p resume:={self.store.directory}'
            )

    # -- generations ----------------------------------------------------------------------
    def _generation_complete(self, done: CompletedGeneration) -> None:
        later = self._dispatch(time.monotonic())  # workers start on the next generation before this one is written
        self._unrecorded += [done, *later]

    def _may_record(self) -> bool:
        """Whether a completed generation waits to be recorded and fewer than two workers are simulating.

        While two or more simulate the generation in flight, on a machine
        with a core per worker the recording would take CPU from one of them
        and so lengthen the generation; once the first of them has answered,
        it waits for the others, and its core is free for the recording. A
        kill -9 before then loses one generation more than it would
        otherwise, which a resume evaluates again (identically).
        """
        waiting = self._recording is not None or bool(self._unrecorded)
        return waiting and len(self.scheduler.busy_workers()) < 2

    def _record_when_free(self) -> None:
        """Take one step of the recording (see _may_record), so that an answer waits for one step at most.

        A generation's recording takes several milliseconds (its messages,
        the bag's flush and fsync, the checkpoint). Done in one go, the last
        answer of the next generation often came in meanwhile and waited for
        all of it, with every worker idle; run()'s loop spins the node
        between steps instead.
        """
        if self._may_record():
            self._record_step()

    def _record_step(self) -> None:
        if self._recording is None:
            self._recording = self._record(self._unrecorded.pop(0))
        if next(self._recording, _DONE) is _DONE:
            self._recording = None

    def _record_all(self) -> None:
        while self._recording is not None or self._unrecorded:
            self._record_step()

    def _record(self, done: CompletedGeneration) -> Iterator[None]:
        """Record a completed generation, in steps (each yield lets answers in), in the order a resume reads."""
        record = done.record
        for count, index in enumerate(sorted(done.answers), 1):
            evaluated: Evaluated = done.answers[index]
            self._emit(self.pub_individuals, ifc.INDIVIDUALS.name, individual_msg(self.run_id, *evaluated))
            if count % RECORD_STEP_INDIVIDUALS == 0:
                yield
        stats = stats_msg(
            self.run_id,
            record,
            self.config.spec.genome_length,
            done.elapsed_s,
            done.evals_per_s,
            len(self.scheduler.alive_workers()),
            done.simulations,
            done.simulated_episodes,
        )
        self._emit(self.pub_stats, ifc.GENERATIONS.name, stats)
        table = self.signer.sign(
            table_msg(
                self.run_id,
                self.config.spec,
                done.best,
                done.best_fitness,
                record.generation,
                self.config.ga.seed,
                self.readings,
            )
        )
        self._emit(self.pub_best, ifc.BEST_TABLE.name, table)
        yield
        self.bag.flush()
        yield
        self.evolution.save(done)  # after the flush: the bag holds this generation
        self.progress.set_postfix(
            best=f'{record.best:.1f}',
            mean=f'{record.mean:.1f}',
            evals_s=f'{done.evals_per_s:.1f}',
            workers=len(self.scheduler.alive_workers()),
        )
        self.progress.update(1)

    def _to_check(self, unit: int) -> bool:
        """Whether this episode of the current generation is evaluated twice (``verify_fraction`` of them).

        The choice hashes run, generation and unit, so it draws nothing from the GA's random stream.
        """
        fraction = self.options.verify_fraction
        if fraction <= 0.0:
            return False
        digest = hashlib.sha256(f'{self.run_id}/{self.scheduler.generation}/{unit}'.encode()).digest()
        return int.from_bytes(digest[:8], 'big') < fraction * 2.0**64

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
            done = self._start_generation(self.evolution.next_generation, plan)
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
                        self.run_id, a.worker_id, a.request_id, a.generation, self._episodes_by_genome(a.indices), batch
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

    def _start_generation(self, generation: int, plan: BatchPlan) -> CompletedGeneration | None:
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

    def _tick(self) -> None:
        now = time.monotonic()
        events = self.scheduler.expire_overdue(now)
        for worker_id in events.lost:
            self._event(
                worker_id,
                WorkerEvent.LOST,
                f'no heartbeat for {self.scheduler.heartbeat_timeout:.1f} s; its work is re-assigned',
            )
        for a in events.timed_out:
            self._event(a.worker_id, WorkerEvent.LOST, f'request {a.request_id} unanswered; re-assigned')
        for worker_id, code in self.local.exited():
            self._event(worker_id, WorkerEvent.EXITED, f'local worker exited with status {code}')
        if not self.evolution.done and self._ready(now):
            self._unrecorded += self._dispatch(now)
        self._record_when_free()
        lone = bool(self._first_answers) and len(self.scheduler.alive_workers()) < 2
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
                self._record_all()  # before the outputs: what the bag holds is what they show
        except OSError as exc:
            self._storage_failed(exc)
        self.progress.close()
        if self.options.verify_fraction > 0:
            self.get_logger().info(f'{self.checked} evaluations repeated on a second worker: all identical')
        if self.forged:
            self.get_logger().warning(f'{self.forged} forged messages ignored')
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
