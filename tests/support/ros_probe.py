"""A test's own ROS node (own Context, the test's domain) that watches EBTS topics."""

from __future__ import annotations

import threading
import time
from collections import defaultdict

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor

from ebts_ga.ros import interfaces as ifc
from ebts_msgs.msg import EvaluationRequest, EvaluationResult, RunInfo, WorkerStatus


class Probe:
    """Subscribes to requests, results and heartbeats; can publish like a coordinator."""

    def __init__(self, domain_id: int, on_request=None):
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node('ebts_test_probe', context=self.context)
        self.lock = threading.Lock()
        self.seen: dict[str, list] = defaultdict(list)
        self.on_request = on_request
        self.node.create_subscription(EvaluationRequest, ifc.REQUESTS.name, self._request, ifc.REQUESTS.qos)
        self.node.create_subscription(
            EvaluationResult, ifc.RESULTS_TOPIC.name, lambda m: self._keep('results', m), ifc.RESULTS_TOPIC.qos
        )
        self.node.create_subscription(
            WorkerStatus, ifc.WORKERS.name, lambda m: self._keep('workers', m), ifc.WORKERS.qos
        )
        self.pub_run = self.node.create_publisher(RunInfo, ifc.RUN_INFO.name, ifc.RUN_INFO.qos)
        self.pub_request = self.node.create_publisher(EvaluationRequest, ifc.REQUESTS.name, ifc.REQUESTS.qos)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._running = True
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _spin(self):
        while self._running and self.context.ok():
            self.executor.spin_once(timeout_sec=0.02)

    def _keep(self, kind, msg):
        with self.lock:
            self.seen[kind].append((time.monotonic(), msg))

    def _request(self, msg):
        self._keep('requests', msg)
        if self.on_request is not None:
            self.on_request(msg)

    def messages(self, kind: str) -> list:
        """Messages seen so far of a kind: requests, results, workers."""
        with self.lock:
            return [m for _, m in self.seen[kind]]

    def close(self):
        self._running = False
        self.thread.join(timeout=5)
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)
