"""Every topic EBTS uses and the QoS it is used with: one place for both.

Only rclpy's QoS types are imported here, so a node that just needs topic
names (a worker, an agent) loads nothing else; the bag writer derives the QoS
it records from these profiles.

Jobs and results are reliable with deep queues (nothing may be dropped);
run info and the best table are transient-local ("latched"), so a worker or a
viewer that starts late still gets them; heartbeats are reliable and shallow.
"""

from __future__ import annotations

from dataclasses import dataclass

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data

JOBS = QoSProfile(
    depth=200,
    history=HistoryPolicy.KEEP_LAST,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
RESULTS = JOBS
LATCHED = QoSProfile(
    depth=20,
    history=HistoryPolicy.KEEP_LAST,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
STATUS = QoSProfile(
    depth=20,
    history=HistoryPolicy.KEEP_LAST,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)

# A deployed agent's inputs and outputs. In lockstep every reading and command
# counts, so they are reliable; a real robot's drivers publish sensor data best
# effort, which SENSOR_DATA (the agent's sensor_qos:=sensor_data) matches.
SENSORS = QoSProfile(
    depth=100,  # a recorder that falls a few frames behind a fast lockstep world still gets every message
    history=HistoryPolicy.KEEP_LAST,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
SENSOR_DATA = qos_profile_sensor_data
# Commands and traces are also kept for late joiners (transient local): a recorder
# whose match with an agent completes just after the agent's first step still gets it.
COMMANDS = QoSProfile(
    depth=100,
    history=HistoryPolicy.KEEP_LAST,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)


@dataclass(frozen=True)
class Topic:
    """A topic name, its message type name and the QoS it is published with."""

    name: str
    type_name: str
    qos: QoSProfile


RUN_INFO = Topic('/ebts/run_info', 'ebts_msgs/msg/RunInfo', LATCHED)
REQUESTS = Topic('/ebts/requests', 'ebts_msgs/msg/EvaluationRequest', JOBS)
RESULTS_TOPIC = Topic('/ebts/results', 'ebts_msgs/msg/EvaluationResult', RESULTS)
WORKERS = Topic('/ebts/workers', 'ebts_msgs/msg/WorkerStatus', STATUS)
GENERATIONS = Topic('/ebts/generation_stats', 'ebts_msgs/msg/GenerationStats', STATUS)
BEST_TABLE = Topic('/ebts/best_table', 'ebts_msgs/msg/BehaviorTable', LATCHED)
# recorded by the coordinator (also published, for live viewers)
INDIVIDUALS = Topic('/ebts/individuals', 'ebts_msgs/msg/Individual', JOBS)
WORKER_EVENTS = Topic('/ebts/worker_events', 'ebts_msgs/msg/WorkerEvent', STATUS)
