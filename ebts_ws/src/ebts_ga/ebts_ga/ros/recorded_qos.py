"""QoS as rosbag2 records it, and back: what the recorders write and ``bag play`` publishes with."""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from ..recording.bag_writer import QosInfo


def recorded_qos(qos: QoSProfile) -> QosInfo:
    """What rosbag2 records of a topic published with ``qos``."""
    return QosInfo(
        depth=qos.depth,
        reliability='reliable' if qos.reliability == ReliabilityPolicy.RELIABLE else 'best_effort',
        durability='transient_local' if qos.durability == DurabilityPolicy.TRANSIENT_LOCAL else 'volatile',
        history='keep_all' if qos.history == HistoryPolicy.KEEP_ALL else 'keep_last',
    )


def profile_of(qos: QosInfo) -> QoSProfile:
    """The QoS profile a recorded topic is published with again (``bag play``)."""
    return QoSProfile(
        depth=max(1, qos.depth),
        history=HistoryPolicy.KEEP_ALL if qos.history == 'keep_all' else HistoryPolicy.KEEP_LAST,
        reliability=ReliabilityPolicy.BEST_EFFORT if qos.reliability == 'best_effort' else ReliabilityPolicy.RELIABLE,
        durability=(
            DurabilityPolicy.TRANSIENT_LOCAL if qos.durability == 'transient_local' else DurabilityPolicy.VOLATILE
        ),
    )
