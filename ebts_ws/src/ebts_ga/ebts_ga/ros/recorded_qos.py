"""QoS as rosbag2 records it, and back: what the recorders write and ``bag play`` publishes with, on which type."""

from __future__ import annotations

import importlib
from typing import Any

from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from ..recording.bag_files import TopicSchema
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


def message_class(type_name: str) -> type | None:
    """The installed Python class of 'pkg/msg/Type', or None."""
    try:
        package, kind, name = type_name.split('/')
        return getattr(importlib.import_module(f'{package}.{kind}'), name)
    except (ValueError, ImportError, AttributeError):
        return None


def recorded_publisher(node: Node, topic: str, schema: TopicSchema, qos: QosInfo | None = None) -> Any | None:
    """A publisher of ``topic`` on its recorded type and QoS, or ``qos`` (None when the type is not installed)."""
    msg_type = message_class(schema.type_name)
    if msg_type is None or schema.message_encoding != 'cdr':
        return None
    qos = qos or QosInfo.from_channel(schema.metadata.get('offered_qos_profiles', ''))
    return node.create_publisher(msg_type, topic, profile_of(qos))
