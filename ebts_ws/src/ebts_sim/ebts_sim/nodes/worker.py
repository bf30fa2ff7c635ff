"""``ros2 run ebts_sim worker``: a PyBullet simulator worker for EBTS runs.

It announces itself every ``heartbeat_period`` seconds (WorkerStatus: id,
host, pid, the tasks it can simulate, the runs whose parameters it holds, its
load), learns each run's parameters from the coordinators' latched RunInfo
(a worker that starts late gets them too), evaluates the requests addressed
to it in batches with the task's evaluator, and answers each with one
Fitness per genome (per-episode detail, row usage, status) and the time it
spent. A bad request -- wrong genome length, values other than 0/1, a run or
task it does not know -- gets an error status for the genomes concerned and
no simulation; it never stops the worker. Every request gets an answer: one
that fails for any other reason is answered STATUS_FAILED with the reason,
so the coordinator can give it to another worker at once.

With a run key (``auth_key_file``) it takes run parameters and requests only
when signed with that key, and signs its heartbeats and answers. For each
run it learns it computes the run's physics fingerprint (one canary
evaluation) and sends it with its heartbeats.

Everything runs on one thread (no lock, no GIL contention with the
simulation): between requests the node spins, and while a request is
simulated it is spun between frames, at most every half heartbeat
period, so heartbeats keep flowing however long a batch takes (with two runs
sharing two cores, a 10-genome hand batch took over 3 s and coordinators
declared the busy worker lost). Heartbeats come from the simulating thread
on purpose: they stop when the simulation stops making progress. Run
parameters that arrive during a simulation are taken up after it, so no
evaluator is made or dropped under a running batch.
"""

from __future__ import annotations

import json
import os
import socket
import sys
import threading
import time
from collections import deque
from dataclasses import dataclass

import numpy as np
from rclpy.executors import ShutdownException, SingleThreadedExecutor, TimeoutException
from rclpy.node import Node

from ebts_ga.core import get_task
from ebts_ga.ros import interfaces as ifc
from ebts_ga.ros.convert import (
    bits_from_msg,
    counts_to_msg,
    episode_msgs,
    failed_result_msg,
    result_msg,
    unanswered_fitness_msg,
    worker_status_msg,
)
from ebts_ga.ros.node_main import node_main
from ebts_ga.ros.parameters import declare_and_read, usage_text
from ebts_ga.ros.signing import Signer
from ebts_ga.run.key import key_path, load_key
from ebts_msgs.msg import EvaluationRequest, EvaluationResult, Fitness, RunInfo, WorkerStatus

from ..batch_evaluator import BatchEvaluator
from ..evaluators import available_tasks, make_evaluator
from ..physics_fingerprint import physics_fingerprint

MAX_PUMPED = 8  # callbacks run between two frames at most: a flood of messages cannot stall a batch
MAX_EVALUATORS = 4  # evaluators (PyBullet worlds) kept for recent runs

PARAMETERS: dict[str, tuple[object, str]] = {
    'worker_id': ('', "unique id of this worker ('' = <host>-<pid>)"),
    'heartbeat_period': (0.25, 'seconds between heartbeats'),
    'slice_genomes': (10, 'genomes of a request simulated side by side in one batch (the rest follow in more batches)'),
    'auth_key_file': ('', "run key: accept only work signed with it ('' = $EBTS_AUTH_KEY_FILE; neither = any)"),
    'task_params_override': (
        '',
        "JSON task parameters this worker applies over every run's: a deliberately different physics, "
        'whose fingerprint coordinators refuse (to check that they do)',
    ),
}


@dataclass
class RunSetup:
    """A run as this worker knows it: its evaluator, or why it has none."""

    info: RunInfo
    evaluator: BatchEvaluator | None
    status: int = Fitness.STATUS_OK
    error: str = ''
    fingerprint: str = ''


class Worker(Node):
    """Evaluates genomes for any run on the ROS domain that addresses it."""

    def __init__(self, stop: threading.Event):
        super().__init__('ebts_worker')
        self._stop = stop
        host = socket.gethostname()
        values = declare_and_read(self, PARAMETERS)
        self.worker_id = str(values['worker_id']) or f'{host}-{os.getpid()}'
        period = float(values['heartbeat_period'])
        if not period > 0:
            raise ValueError(f'heartbeat_period must be > 0, got {period}')
        self.slice = int(values['slice_genomes'])
        if self.slice < 1:
            raise ValueError(f'slice_genomes must be >= 1, got {self.slice}')
        try:
            self.override = json.loads(str(values['task_params_override']) or '{}')
        except ValueError as exc:
            raise ValueError(f'task_params_override is not JSON: {exc}') from None
        if not isinstance(self.override, dict):
            raise ValueError('task_params_override must be a JSON object')
        self.signer = Signer(load_key(key_path(str(values['auth_key_file']))))
        self._refused: set[str] = set()  # runs whose unsigned or wrongly signed traffic was logged once
        self._fingerprints: dict[tuple[str, int, str], str] = {}
        self.hostname = host
        self.tasks = available_tasks()
        self.runs: dict[str, RunSetup] = {}
        self._evaluators: dict[tuple[str, int, str], BatchEvaluator] = {}
        self.jobs: deque[EvaluationRequest] = deque()
        self._deferred_runs: deque[RunInfo] = deque()  # run parameters that came during a simulation
        self.busy = False
        self.pump = lambda: None  # set by the main loop: spins the node once without waiting
        self._pump_every = period / 2
        self._pumped_at = 0.0
        self.evaluated = 0
        # whose world to build while idle, for how many arenas (the last batch's)
        self._next_batch: tuple[BatchEvaluator, int] | None = None
        self.pub_results = self.create_publisher(EvaluationResult, ifc.RESULTS.name, ifc.RESULTS.qos)
        self.pub_status = self.create_publisher(WorkerStatus, ifc.WORKERS.name, ifc.WORKERS.qos)
        self.create_subscription(RunInfo, ifc.RUN_INFO.name, self._on_run_info, ifc.RUN_INFO.qos)
        self.create_subscription(EvaluationRequest, ifc.REQUESTS.name, self._on_request, ifc.REQUESTS.qos)
        self.create_timer(period, self._heartbeat)
        self.get_logger().info(f'worker {self.worker_id} ready: tasks {", ".join(self.tasks)}')

    # -- ROS callbacks --------------------------------------------------------------------
    def _refuse(self, run_id: str, what: str, why: str) -> None:
        if run_id not in self._refused:
            self._refused.add(run_id)
            self.get_logger().warning(f'run {run_id}: {what} {why} (this worker\'s key); ignored')

    def _on_run_info(self, msg: RunInfo) -> None:
        # learned by the main loop (learn_runs), not here: a run's fingerprint takes a second or more, during
        # which the node spins for its heartbeats, as it does through a long batch
        self._deferred_runs.append(msg)

    def learn_runs(self) -> None:
        """Learn the runs heard since the last call; heartbeats go on (busy) while their fingerprints are computed."""
        while self._deferred_runs:
            self.busy = True
            try:
                self._learn_run(self._deferred_runs.popleft())
            finally:
                self.busy = False

    def _learn_run(self, msg: RunInfo) -> None:
        if msg.run_id in self.runs:
            return
        why = self.signer.refusal(msg)
        if why:
            self._refuse(msg.run_id, 'run parameters', why)
            return
        setup = RunSetup(msg, None)
        if msg.task not in self.tasks:
            setup.status, setup.error = Fitness.STATUS_UNKNOWN_TASK, f'this worker cannot simulate task {msg.task!r}'
        else:
            try:
                # a RunInfo without a reading is from before it existed: the reading's first value
                recorded = get_task(msg.task).params_type.recorded(json.loads(msg.task_params_json or '{}'))
                params = {**recorded, **self.override}
                key = (msg.task, int(msg.agents), json.dumps(params, sort_keys=True))
                evaluator = self._evaluators.get(key)
                if evaluator is None:
                    evaluator = make_evaluator(msg.task, int(msg.agents), params)
                    self._evaluators[key] = evaluator
                    self._forget_old_evaluators(keep=key)
                if evaluator.spec.genome_length != msg.genome_length:
                    raise ValueError(
                        f'genome length {msg.genome_length} does not fit task {msg.task!r} '
                        f'({evaluator.spec.genome_length})'
                    )
                if key not in self._fingerprints:
                    self._fingerprints[key] = physics_fingerprint(evaluator, self._between_frames)
                setup.evaluator, setup.fingerprint = evaluator, self._fingerprints[key]
            except (ValueError, TypeError) as exc:
                setup.status, setup.error = Fitness.STATUS_UNKNOWN_TASK, f'bad run parameters: {exc}'
        self.runs[msg.run_id] = setup
        if setup.evaluator is None:
            self.get_logger().warning(f'run {msg.run_id}: {setup.error}')
        else:
            self.get_logger().info(
                f'run {msg.run_id}: {msg.task} with {msg.agents} agents, physics fingerprint {setup.fingerprint}'
            )

    def _forget_old_evaluators(self, keep: tuple[str, int, str]) -> None:
        while len(self._evaluators) > MAX_EVALUATORS:
            oldest = next(k for k in self._evaluators if k != keep)
            self._evaluators.pop(oldest).close()
            self._fingerprints.pop(oldest, None)
            for setup in self.runs.values():
                if setup.evaluator is not None and setup.evaluator not in self._evaluators.values():
                    setup.evaluator = None
                    setup.status, setup.error = Fitness.STATUS_UNKNOWN_RUN, 'run parameters expired on this worker'

    def _on_request(self, msg: EvaluationRequest) -> None:
        if msg.worker_id != self.worker_id:
            return
        why = self.signer.refusal(msg)
        if why:
            self._refuse(msg.run_id, 'requests', why)
            return
        self.jobs.append(msg)

    def _heartbeat(self) -> None:
        state = (
            WorkerStatus.STATE_STOPPING
            if self._stop.is_set()
            else (WorkerStatus.STATE_BUSY if self.busy else WorkerStatus.STATE_IDLE)
        )
        held = [(run, setup.fingerprint) for run, setup in self.runs.items() if setup.evaluator is not None]
        status = self.signer.sign(
            worker_status_msg(
                stamp=self.get_clock().now().to_msg(),
                worker_id=self.worker_id,
                hostname=self.hostname,
                pid=os.getpid(),
                tasks=self.tasks,
                runs=[run for run, _ in held],
                fingerprints=[fingerprint for _, fingerprint in held],
                state=state,
                queued=len(self.jobs),
                evaluated=self.evaluated,
            )
        )
        self.pub_status.publish(status)

    # -- evaluation ---------------------------------------------------------------------
    def work_one(self) -> bool:
        """Learn the runs heard, then answer the oldest queued request, if any; returns whether there was one."""
        self.learn_runs()
        if not self.jobs:
            return False
        request = self.jobs.popleft()
        self.busy = True
        try:
            answer = self.evaluate(request)
        except Exception as exc:  # never let one request take the worker down, nor go unanswered
            self.get_logger().error(f'request {request.request_id} failed: {exc!r}')
            answer = failed_result_msg(request, self.worker_id, f'worker error: {exc!r}')
        finally:
            self.busy = False
        self.pub_results.publish(self.signer.sign(answer))
        self.learn_runs()
        self._prepare_next()
        return True

    def _prepare_next(self) -> None:
        """Build the world of a next batch like the last one now, between the answer and the next request.

        A generation's requests come when every worker has answered and the
        coordinator has taken its turn; building the world meanwhile takes it
        off the next batch's time (BatchEvaluator.prepare; no result changes).
        """
        if self._next_batch is None:
            return
        evaluator, arenas = self._next_batch
        self._next_batch = None
        if not any(evaluator is kept for kept in self._evaluators.values()):
            return  # closed since: its run's parameters expired
        try:
            evaluator.prepare(arenas)
        except Exception as exc:  # the next batch makes its world itself, as without this
            self.get_logger().warning(f'could not build the next world ahead: {exc!r}')

    def _between_frames(self) -> None:
        """Spin the node (heartbeats, queued requests) if half a heartbeat period has passed."""
        now = time.monotonic()
        if now - self._pumped_at >= self._pump_every:
            self._pumped_at = now
            self.pump()

    def evaluate(self, request: EvaluationRequest) -> EvaluationResult:
        """Answer one request: evaluate its valid genomes on their episodes in one batch, flag the others."""
        started = time.perf_counter()
        setup = self.runs.get(request.run_id)
        results: list[Fitness] = []
        valid: list[tuple[Fitness, np.ndarray, list[int]]] = []
        for genome in request.genomes:
            f = unanswered_fitness_msg(request.run_id, genome)
            results.append(f)
            if setup is None:
                f.status, f.error = Fitness.STATUS_UNKNOWN_RUN, f'no parameters for run {request.run_id!r}'
                continue
            if setup.evaluator is None:
                f.status, f.error = setup.status, setup.error
                continue
            bits = bits_from_msg(genome.bits)
            length = setup.evaluator.spec.genome_length
            count = setup.evaluator.episodes_per_evaluation
            episodes = [int(e) for e in genome.episodes] or list(range(count))
            if bits.shape != (length,) or not np.all((bits == 0) | (bits == 1)):
                f.status = Fitness.STATUS_BAD_GENOME
                f.error = (
                    f'genome has {bits.size} bits, task needs {length}'
                    if bits.size != length
                    else 'genome bits must be 0 or 1'
                )
                continue
            if episodes != sorted(set(episodes)) or not all(0 <= e < count for e in episodes):
                f.status = Fitness.STATUS_BAD_GENOME
                f.error = f'episodes {episodes} are not ascending distinct episodes of 0..{count - 1}'
                continue
            valid.append((f, bits.astype(np.uint8), episodes))
        if valid:
            assert setup is not None and setup.evaluator is not None  # genomes are valid only then
            try:
                self._next_batch = (setup.evaluator, sum(len(e) for _, _, e in valid[: self.slice]))
                for start in range(0, len(valid), self.slice):
                    part = valid[start : start + self.slice]
                    batch = setup.evaluator.evaluate_episodes(
                        [bits for _, bits, _ in part], [e for _, _, e in part], between_frames=self._between_frames
                    )
                    for (f, _, _), evaluation, usage, episode_usage in zip(
                        part, batch.evaluations, batch.row_usage, batch.episode_usage, strict=True
                    ):
                        f.status = Fitness.STATUS_OK
                        f.fitness = float(evaluation.fitness)
                        f.episodes = episode_msgs(evaluation.episodes, episode_usage)
                        f.row_usage = counts_to_msg(usage)
                    self.evaluated += len(part)
            except Exception as exc:  # a simulation failure is reported, not fatal
                for f, _, _ in valid:
                    f.status, f.error = Fitness.STATUS_FAILED, f'simulation failed: {exc!r}'
        return result_msg(request, self.worker_id, results, time.perf_counter() - started)

    def close(self) -> None:
        """Release the PyBullet worlds."""
        for evaluator in self._evaluators.values():
            evaluator.close()


USAGE = usage_text(
    'ebts_sim worker',
    'A PyBullet simulator worker: evaluates the genomes EBTS coordinators on this ROS domain send to it.',
    PARAMETERS,
)


def _run(stop: threading.Event) -> int:
    node = Worker(stop)
    executor = SingleThreadedExecutor()
    executor.add_node(node)

    def pump() -> None:
        # Run what is ready now. One wait collects every ready callback and the next calls hand
        # them out; spinning a fixed number of times instead cost a wait each time (~0.2 ms CPU).
        for _ in range(MAX_PUMPED):
            try:
                handler, _, _ = executor.wait_for_ready_callbacks(0.0)
            except (TimeoutException, ShutdownException):
                return
            handler()
            if handler.exception() is not None:
                raise handler.exception()

    node.pump = pump
    try:
        while not stop.is_set():
            executor.spin_once(timeout_sec=0.0 if node.jobs else 0.2)
            node.work_one()
        return 0
    finally:
        node.close()
        node.destroy_node()


def main(args: list[str] | None = None) -> int:
    """Entry point of ``ros2 run ebts_sim worker``."""
    return node_main('worker', USAGE, args, _run, (ValueError,))


if __name__ == '__main__':
    sys.exit(main())
