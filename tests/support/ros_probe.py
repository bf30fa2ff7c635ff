"""A test's own ROS node (own Context, the test's domain) that watches EBTS topics."""

from __future__ import annotations

from ebts_ga.ros import interfaces as ifc
from ebts_msgs.msg import EvaluationRequest, EvaluationResult, RunInfo, WorkerStatus

from .probe_node import ProbeNode


class Probe(ProbeNode):
    """Subscribes to requests, results and heartbeats; can publish like a coordinator."""

    def __init__(self, domain_id: int, on_request=None):
        super().__init__(domain_id, 'ebts_test_probe')
        self.on_request = on_request
        self.node.create_subscription(EvaluationRequest, ifc.REQUESTS.name, self._request, ifc.REQUESTS.qos)
        self.node.create_subscription(EvaluationResult, ifc.RESULTS.name, self.keeper('results'), ifc.RESULTS.qos)
        self.node.create_subscription(WorkerStatus, ifc.WORKERS.name, self.keeper('workers'), ifc.WORKERS.qos)
        self.pub_run = self.node.create_publisher(RunInfo, ifc.RUN_INFO.name, ifc.RUN_INFO.qos)
        self.pub_request = self.node.create_publisher(EvaluationRequest, ifc.REQUESTS.name, ifc.REQUESTS.qos)
        self.start()

    def _request(self, msg):
        self.keep('requests', msg)
        if self.on_request is not None:
            self.on_request(msg)
