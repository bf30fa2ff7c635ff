"""The QoS of every topic EBTS uses, and the evolution's topics with their types and QoS.

Only rclpy's QoS types are imported here; the names themselves are in
:mod:`.topic_names`, which the bag tools read without ROS. The bag writer
derives the QoS it records from these profiles.

Jobs and results are reliable with deep queues (nothing may be dropped);
run info and the best table are transient-local ("latched"), so a worker or a
viewer that starts late still gets them; heartbeats are reliable and shallow.
"""

from __future__ import annotations

from dataclasses import dataclass

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data

from . import topic_names

JOBS = QoSProfile(
    depth=200,
    history=HistoryPolicy.KEEP_LAST,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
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
    # a recorder that falls behind a fast lockstep world still gets every message: at depth 100 a deploy's
    # recorder, on a loaded 2-core machine, fell more than 100 frames behind and lost 22 of 270 (2026-12-24)
    depth=1000,
    history=HistoryPolicy.KEEP_LAST,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
SENSOR_DATA = qos_profile_sensor_data
# Commands and traces are also kept for late joiners (transient local): a recorder
# whose match with an agent completes just after the agent's first step still gets it.
COMMANDS = QoSProfile(
    depth=1000,  # as SENSORS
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


RUN_INFO = Topic(topic_names.RUN_INFO, 'ebts_msgs/msg/RunInfo', LATCHED)
REQUESTS = Topic(topic_names.REQUESTS, 'ebts_msgs/msg/EvaluationRequest', JOBS)
RESULTS = Topic(topic_names.RESULTS, 'ebts_msgs/msg/EvaluationResult', JOBS)
WORKERS = Topic(topic_names.WORKERS, 'ebts_msgs/msg/WorkerStatus', STATUS)
GENERATIONS = Topic(topic_names.GENERATION_STATS, 'ebts_msgs/msg/GenerationStats', STATUS)
BEST_TABLE = Topic(topic_names.BEST_TABLE, 'ebts_msgs/msg/BehaviorTable', LATCHED)
# recorded by the coordinator (also published, for live viewers)
INDIVIDUALS = Topic(topic_names.INDIVIDUALS, 'ebts_msgs/msg/Individual', JOBS)
WORKER_EVENTS = Topic(topic_names.WORKER_EVENTS, 'ebts_msgs/msg/WorkerEvent', STATUS)
