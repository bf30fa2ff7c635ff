"""``ros2 run ebts_ga coordinator``: a whole evolution over ROS 2 workers, recorded to MCAP.

The coordinator publishes the run's parameters (latched), waits for workers,
hands each generation's genomes to them, checks their answers, drives the
simple GA with their fitness, records every generation to the run's bag and
checkpoint, publishes generation statistics and the best table (latched),
and at the end writes the best table, its rules and the fitness plot into
the run directory, whose path it prints on stdout.

This node is the ROS wiring (parameters, publishers, subscriptions, the
spin loop, exit statuses) of ebts_ga.run.coordination, which does all of that
without ROS; its parameters are resolved by ebts_ga.run.settings.
Parameters (``--ros-args -p name:=value`` or ``--params-file``): see
``ros2 run ebts_ga coordinator --help``.
"""

from __future__ import annotations

import sys
import threading
import time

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

from ..cli import fail
from ..ros import dds_profile
from ..ros import interfaces as ifc
from ..ros.node_main import node_main
from ..ros.parameters import declare_and_read, usage_text
from ..ros.signing import Signer
from ..run.config import SettingsError
from ..run.coordination import Coordination
from ..run.key import RunKeyError, key_id, load_key
from ..run.local_workers import LocalWorkerError
from ..run.settings import PARAMETERS, resolve_coordinator_settings
from ..run.store import RunStoreError

FAILED_STATUS = 4  # exit status of a run stopped because a genome could not be evaluated
CANNOT_WRITE_STATUS = 5  # exit status of a run stopped by its storage (full, failing, read-only, over quota)
NO_WORKER_STATUS = 3  # exit status of a run that had no worker for worker_wait seconds
PUBLISHED = (
    (ifc.RUN_INFO, RunInfo),
    (ifc.REQUESTS, EvaluationRequest),
    (ifc.GENERATIONS, GenerationStats),
    (ifc.BEST_TABLE, BehaviorTableMsg),
    (ifc.INDIVIDUALS, Individual),
    (ifc.WORKER_EVENTS, WorkerEvent),
)


class Coordinator(Node):
    """Runs one evolution (new or resumed) to its end."""

    def __init__(self, stop: threading.Event):
        super().__init__('ebts_coordinator')
        self._stop = stop
        config, self.options = resolve_coordinator_settings(declare_and_read(self, PARAMETERS))
        key = load_key(self.options.auth_key_file)
        signer = Signer(key)
        self._pubs = {t.name: self.create_publisher(kind, t.name, t.qos) for t, kind in PUBLISHED}
        self.coordination = Coordination(
            config,
            self.options,
            signer,
            serialize_message,
            lambda topic, data: self._pubs[topic].publish(data),
            self._stamp,
            self.get_logger(),
            lambda data: deserialize_message(data, Individual),
        )
        self.create_subscription(WorkerStatus, ifc.WORKERS.name, self.coordination.heartbeat, ifc.WORKERS.qos)
        self.create_subscription(EvaluationResult, ifc.RESULTS.name, self.coordination.answer, ifc.RESULTS.qos)
        c, first = self.coordination.config, self.coordination.evolution.ga.generation + 1
        self.get_logger().info(
            f'run {c.run_id} in {self.coordination.store.directory}: {c.task}, {c.agents} agents, generations {first}..'
            f'{c.generations - 1}, {self.options.local_workers} local workers, '
            + (f'traffic signed with key {key_id(key)}' if key is not None else 'traffic unsigned')
        )
        if key is None and not dds_profile.loopback_only():
            self.get_logger().warning(
                'the loopback-only DDS profile is off and no auth_key_file is set: any process that reaches '
                'this ROS domain can forge results (make a key with `ros2 run ebts_ga keygen`)'
            )

    def _stamp(self) -> Time:
        return self.get_clock().now().to_msg()

    def spin_to_end(self) -> int:
        """Spin until the run is complete or a stop signal comes; returns the exit status."""
        run, wait = self.coordination, self.options.worker_wait
        waiting_since = time.monotonic()
        executor = SingleThreadedExecutor()
        executor.add_node(self)
        status = 0
        try:
            while not run.evolution.done and not self._stop.is_set() and not run.failure:
                # callbacks wake it at once; 0.1 s bounds timeout checks; no wait between recording steps
                executor.spin_once(timeout_sec=0.0 if run.may_record() else 0.1)
                run.tick()
                if run.scheduler.alive_workers():
                    waiting_since = time.monotonic()
                elif time.monotonic() - waiting_since > wait:
                    self.get_logger().error(
                        f'no worker for {wait:.0f} s; giving up (start workers with `ros2 run ebts_sim worker`)'
                    )
                    status = NO_WORKER_STATUS
                    break
        except OSError as exc:
            run.storage_failed(exc)
        finally:
            executor.remove_node(self)
            run.finish()
        if self._stop.is_set() and not run.evolution.done:
            self.get_logger().info(
                f'interrupted after generation {run.evolution.ga.generation}; '
                f'resume with -p resume:={run.store.directory}'
            )
        return status


def _run(stop: threading.Event) -> int:
    node = Coordinator(stop)
    try:
        status = node.spin_to_end()
        run = node.coordination
        if run.cannot_write:
            resume = f'ros2 run ebts_ga coordinator --ros-args -p resume:={run.store.directory}'
            return fail('coordinator', f'{run.cannot_write}; the run is resumable: {resume}', CANNOT_WRITE_STATUS)
        if run.failure:
            return fail('coordinator', run.failure, FAILED_STATUS)
        if status == 0:  # finished, or interrupted cleanly (resumable)
            print(run.store.directory.resolve(), flush=True)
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
