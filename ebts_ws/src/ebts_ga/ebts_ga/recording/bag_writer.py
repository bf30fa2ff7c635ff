"""Writing a run as a rosbag2 bag: ``metadata.yaml`` plus MCAP files (ros2msg + CDR).

Each coordinator session writes one MCAP file (``<name>_<k>.mcap``; a
resumed run adds the next k). Messages are serialized by rclpy (CDR, as
rosbag2 stores them) under ``ros2msg`` schemas holding full definitions, so
rosbags, mcap-ros2-support, Foxglove and ``ros2 bag`` read the bag without
EBTS. ``flush`` closes the current chunk (with its CRC), fsyncs the file and
rewrites ``metadata.yaml``: after a kill -9 everything written before the last
flush stays readable. ``close`` writes the MCAP summary as well.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
from mcap.writer import CompressionType, Writer
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message

from ..core.atomic_write import write_atomic
from .msgdefs import message_definition, type_hash

_Dumper: type[yaml.SafeDumper] = getattr(yaml, 'CSafeDumper', yaml.SafeDumper)  # libyaml when available: fast


class _NoAliasDumper(_Dumper):  # type: ignore[valid-type, misc]
    """Plain YAML without anchors/aliases (every QoS entry written out), as rosbag2 writes it."""

    def ignore_aliases(self, data: Any) -> bool:
        return True


def _dump(data: Any) -> str:
    return yaml.dump(data, Dumper=_NoAliasDumper, sort_keys=False)


DEFAULT_CHUNK_SIZE = 64 * 1024  # small chunks bound what a kill -9 can lose
METADATA_VERSION = 9  # rosbag2 on Jazzy


@dataclass(frozen=True)
class QosInfo:
    """The QoS a topic was offered with, as rosbag2 records it."""

    depth: int = 10
    reliability: str = 'reliable'  # or best_effort
    durability: str = 'volatile'  # or transient_local
    history: str = 'keep_last'

    @classmethod
    def from_profile(cls, qos: QoSProfile) -> 'QosInfo':
        """What rosbag2 records of a topic published with ``qos``."""
        return cls(
            depth=qos.depth,
            reliability='reliable' if qos.reliability == ReliabilityPolicy.RELIABLE else 'best_effort',
            durability='transient_local' if qos.durability == DurabilityPolicy.TRANSIENT_LOCAL else 'volatile',
        )

    def as_metadata(self) -> dict[str, Any]:
        """rosbag2 (version 9) QoS entry."""
        infinite = {'sec': 9223372036, 'nsec': 854775807}
        return {
            'history': self.history,
            'depth': self.depth,
            'reliability': self.reliability,
            'durability': self.durability,
            'deadline': infinite,
            'lifespan': infinite,
            'liveliness': 'automatic',
            'liveliness_lease_duration': infinite,
            'avoid_ros_namespace_conventions': False,
        }


@dataclass
class FileInfo:
    """What metadata.yaml says about one MCAP file of the bag."""

    path: str
    starting_ns: int = 0
    ending_ns: int = 0
    message_count: int = 0

    def as_metadata(self) -> dict[str, Any]:
        """rosbag2 ``files`` entry."""
        return {
            'path': self.path,
            'starting_time': {'nanoseconds_since_epoch': self.starting_ns},
            'duration': {'nanoseconds': max(0, self.ending_ns - self.starting_ns)},
            'message_count': self.message_count,
        }


@dataclass
class TopicInfo:
    """A topic of the bag and its message count over all files."""

    name: str
    type_name: str
    qos: QosInfo = field(default_factory=QosInfo)
    count: int = 0


class BagWriter:
    """Appends one MCAP file to a rosbag2 bag directory and keeps its metadata.yaml true."""

    def __init__(
        self,
        directory: str | os.PathLike[str],
        name: str,
        *,
        previous_files: list[FileInfo] | None = None,
        previous_topics: dict[str, TopicInfo] | None = None,
        chunk_size: int = DEFAULT_CHUNK_SIZE,
        custom_data: dict[str, str] | None = None,
    ):
        self.directory = Path(directory)
        self.directory.mkdir(parents=True, exist_ok=True)
        self.files = list(previous_files or [])
        self.topics: dict[str, TopicInfo] = dict(previous_topics or {})
        self.custom_data = dict(custom_data or {})
        self.file = FileInfo(f'{name}_{len(self.files)}.mcap')
        self.path = self.directory / self.file.path
        self._stream = open(self.path, 'xb')
        self._writer = Writer(self._stream, chunk_size=chunk_size, compression=CompressionType.ZSTD, enable_crcs=True)
        self._writer.start(profile='ros2', library='ebts')
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self._sequence = 0
        self._closed = False
        self.write_metadata()

    def add_topic(self, topic: str, type_name: str, qos: QosInfo | None = None) -> None:
        """Declare a topic (idempotent) before writing to it."""
        if topic in self._channels:
            return
        if type_name not in self._schemas:
            self._schemas[type_name] = self._writer.register_schema(
                name=type_name, encoding='ros2msg', data=message_definition(type_name).encode()
            )
        info = self.topics.get(topic) or TopicInfo(topic, type_name, qos or QosInfo())
        self.topics[topic] = info
        qos_yaml = _dump([info.qos.as_metadata()])
        self._channels[topic] = self._writer.register_channel(
            topic=topic,
            message_encoding='cdr',
            schema_id=self._schemas[type_name],
            metadata={'offered_qos_profiles': qos_yaml},
        )

    def write(self, topic: str, message: Any, log_time_ns: int | None = None) -> None:
        """Serialize (CDR) and append one ROS message to a declared topic."""
        self.write_serialized(topic, serialize_message(message), log_time_ns)

    def write_serialized(self, topic: str, data: bytes, log_time_ns: int | None = None) -> None:
        """Append an already CDR-serialized message."""
        stamp = time.time_ns() if log_time_ns is None else log_time_ns
        self._writer.add_message(
            channel_id=self._channels[topic], log_time=stamp, data=data, publish_time=stamp, sequence=self._sequence
        )
        self._sequence += 1
        f = self.file
        f.starting_ns = stamp if f.message_count == 0 else min(f.starting_ns, stamp)
        f.ending_ns = max(f.ending_ns, stamp)
        f.message_count += 1
        self.topics[topic].count += 1

    def flush(self) -> None:
        """Close the open chunk, fsync, and rewrite metadata.yaml."""
        self._writer.flush()
        os.fsync(self._stream.fileno())
        self.write_metadata()

    def close(self) -> None:
        """Finish the MCAP file (summary) and write the final metadata.yaml."""
        if self._closed:
            return
        self._closed = True
        self._writer.add_metadata('rosbag2', {'serialized_metadata': _dump(self._info()), 'ROS_DISTRO': 'jazzy'})
        self._writer.finish()
        self._stream.flush()
        os.fsync(self._stream.fileno())
        self._stream.close()
        self.write_metadata()

    def _info(self) -> dict[str, Any]:
        files = [*self.files, self.file]
        starts = [f.starting_ns for f in files if f.message_count]
        ends = [f.ending_ns for f in files if f.message_count]
        start = min(starts) if starts else 0
        return {
            'version': METADATA_VERSION,
            'storage_identifier': 'mcap',
            'duration': {'nanoseconds': (max(ends) - start) if ends else 0},
            'starting_time': {'nanoseconds_since_epoch': start},
            'message_count': sum(f.message_count for f in files),
            'topics_with_message_count': [
                {
                    'topic_metadata': {
                        'name': t.name,
                        'type': t.type_name,
                        'serialization_format': 'cdr',
                        'offered_qos_profiles': [t.qos.as_metadata()],
                        'type_description_hash': type_hash(t.type_name),
                    },
                    'message_count': t.count,
                }
                for t in self.topics.values()
            ],
            'compression_format': '',
            'compression_mode': '',
            'relative_file_paths': [f.path for f in files],
            'files': [f.as_metadata() for f in files],
            'custom_data': self.custom_data,
            'ros_distro': 'jazzy',
        }

    def write_metadata(self) -> None:
        """Atomically (re)write metadata.yaml.

        Not fsynced: it is rewritten after every flush of the (fsynced) MCAP file.
        """
        write_atomic(
            self.directory / 'metadata.yaml', _dump({'rosbag2_bagfile_information': self._info()}), durable=False
        )

    def __enter__(self) -> 'BagWriter':
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
