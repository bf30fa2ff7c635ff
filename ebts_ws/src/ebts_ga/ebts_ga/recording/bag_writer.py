"""Writing a run as a rosbag2 bag: ``metadata.yaml`` plus MCAP files (ros2msg + CDR).

Each coordinator session writes one MCAP file (``<name>_<k>.mcap``; a
resumed run adds the next k). Messages are CDR (as rosbag2 stores them) under
``ros2msg`` schemas holding full definitions, and each channel carries
``offered_qos_profiles`` and ``topic_type_hash`` as rosbag2's MCAP plugin
writes them, so rosbags, Foxglove and ``ros2 bag`` read
the bag without EBTS. Alignment padding is zeroed before a message is
written (rclpy leaves stale bytes of earlier messages there), so a
deterministic run records byte-identical messages. ``flush`` closes the
current chunk (with its CRC), fsyncs the file and rewrites ``metadata.yaml``:
after a kill -9 everything written before the last flush stays readable.
``close`` writes the MCAP summary as well.

No rclpy here (the bag tools copy bags without ROS): ``write`` serializes
with rclpy, imported when first called.
"""

from __future__ import annotations

import os
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
from mcap.writer import CompressionType, Writer

from ..core.atomic_write import write_atomic
from ..write_errors import naming
from .cdr import CdrError, MessageCodec, compiled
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
    def from_metadata(cls, entry: Any) -> 'QosInfo':
        """Inverse of ``as_metadata`` (missing or odd values fall back to the defaults)."""
        entry = entry if isinstance(entry, dict) else {}
        default = cls()

        def word(key: str, allowed: tuple[str, ...], fallback: str) -> str:
            value = str(entry.get(key, fallback)).lower()
            return value if value in allowed else fallback

        try:
            depth = int(entry.get('depth', default.depth))
        except (TypeError, ValueError):
            depth = default.depth
        return cls(
            depth=depth,
            reliability=word('reliability', ('reliable', 'best_effort'), default.reliability),
            durability=word('durability', ('volatile', 'transient_local'), default.durability),
            history=word('history', ('keep_last', 'keep_all'), default.history),
        )

    @classmethod
    def from_channel(cls, offered_qos_profiles: str) -> 'QosInfo':
        """The QoS of a channel's ``offered_qos_profiles`` metadata (YAML list; its first entry)."""
        try:
            entries = yaml.safe_load(offered_qos_profiles or '[]')
        except yaml.YAMLError:
            entries = None
        return cls.from_metadata(entries[0] if isinstance(entries, list) and entries else {})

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

    def count(self, log_time_ns: int) -> None:
        """One more message in the file, logged at ``log_time_ns``."""
        self.starting_ns = log_time_ns if self.message_count == 0 else min(self.starting_ns, log_time_ns)
        self.ending_ns = max(self.ending_ns, log_time_ns)
        self.message_count += 1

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
    type_hash: str = ''  # RIHS01 hash ('' = look it up in the installed packages)

    @property
    def hash(self) -> str:
        """The type description hash to record."""
        return self.type_hash or type_hash(self.type_name)


def bag_information(
    files: Sequence[FileInfo], topics: Iterable[TopicInfo], custom_data: dict[str, str]
) -> dict[str, Any]:
    """The ``rosbag2_bagfile_information`` of a bag of these files and topics (metadata.yaml, version 9)."""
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
                    'type_description_hash': t.hash,
                },
                'message_count': t.count,
            }
            for t in topics
        ],
        'compression_format': '',
        'compression_mode': '',
        'relative_file_paths': [f.path for f in files],
        'files': [f.as_metadata() for f in files],
        'custom_data': custom_data,
        'ros_distro': 'jazzy',
    }


def write_bag_information(directory: Path, information: dict[str, Any]) -> None:
    """Atomically (re)write ``directory``/metadata.yaml (not fsynced)."""
    write_atomic(directory / 'metadata.yaml', _dump({'rosbag2_bagfile_information': information}), durable=False)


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
        canonical: bool = True,
    ):
        """Start ``<directory>/<name>_<k>.mcap`` (k = the number of earlier files).

        ``canonical`` zeroes CDR padding; a copy of another bag passes False to keep its bytes.
        """
        self.directory = Path(directory)
        self.directory.mkdir(parents=True, exist_ok=True)
        self.files = list(previous_files or [])
        self.topics: dict[str, TopicInfo] = dict(previous_topics or {})
        self.custom_data = dict(custom_data or {})
        self.file = FileInfo(f'{name}_{len(self.files)}.mcap')
        self.path = self.directory / self.file.path
        self._stream = open(self.path, 'xb')
        # CRCs of every chunk, the summary and the whole data section: any flipped byte of a complete file shows
        self._writer = Writer(
            self._stream,
            chunk_size=chunk_size,
            compression=CompressionType.ZSTD,
            enable_crcs=True,
            enable_data_crcs=True,
        )
        self._writer.start(profile='ros2', library='ebts')
        self._schemas: dict[tuple[str, str, bytes], int] = {}
        self._channels: dict[str, int] = {}
        self._codecs: dict[str, MessageCodec | None] = {}
        self.canonical = canonical
        self._sequence = 0
        self._closed = False
        self.write_metadata()

    def add_topic(
        self,
        topic: str,
        type_name: str,
        qos: QosInfo | None = None,
        *,
        definition: bytes | None = None,
        schema_encoding: str = 'ros2msg',
        message_encoding: str = 'cdr',
        channel_metadata: dict[str, str] | None = None,
    ) -> None:
        """Declare a topic (idempotent) before writing to it.

        The schema is the installed definition of ``type_name``, or ``definition``
        (as another bag recorded it). ``channel_metadata`` adds or overrides channel keys.
        """
        if topic in self._channels:
            return
        data = message_definition(type_name).encode() if definition is None else bytes(definition)
        key = (type_name, schema_encoding, data)
        if key not in self._schemas:
            self._schemas[key] = self._writer.register_schema(name=type_name, encoding=schema_encoding, data=data)
        extra = dict(channel_metadata or {})
        info = self.topics.get(topic) or TopicInfo(
            topic, type_name, qos or QosInfo(), type_hash=extra.get('topic_type_hash', '')
        )
        self.topics[topic] = info
        metadata = {'offered_qos_profiles': _dump([info.qos.as_metadata()])}
        if message_encoding == 'cdr' and schema_encoding == 'ros2msg':
            metadata['topic_type_hash'] = info.hash
        metadata.update(extra)
        self._channels[topic] = self._writer.register_channel(
            topic=topic, message_encoding=message_encoding, schema_id=self._schemas[key], metadata=metadata
        )
        codec = None
        if self.canonical and message_encoding == 'cdr' and schema_encoding == 'ros2msg':
            try:
                codec = compiled(type_name, data.decode('utf-8'))
            except (CdrError, UnicodeDecodeError):
                codec = None  # written as given
        self._codecs[topic] = codec

    def write(self, topic: str, message: Any, log_time_ns: int | None = None) -> None:
        """Serialize (CDR, by rclpy) and append one ROS message to a declared topic."""
        from rclpy.serialization import serialize_message  # only ROS callers use this

        self.write_serialized(topic, serialize_message(message), log_time_ns)

    def write_serialized(
        self,
        topic: str,
        data: bytes,
        log_time_ns: int | None = None,
        publish_time_ns: int | None = None,
        sequence: int | None = None,
    ) -> None:
        """Append an already serialized message (its CDR padding zeroed when the writer is canonical)."""
        stamp = time.time_ns() if log_time_ns is None else log_time_ns
        codec = self._codecs.get(topic)
        if codec is not None:
            try:
                data = codec.canonical(data)
            except CdrError:
                pass  # a message that does not fit its definition is kept as it came
        with naming(self.path):  # a chunk that fills is written out here
            self._writer.add_message(
                channel_id=self._channels[topic],
                log_time=stamp,
                data=data,
                publish_time=stamp if publish_time_ns is None else publish_time_ns,
                sequence=self._sequence if sequence is None else sequence,
            )
        self._sequence += 1
        self.file.count(stamp)
        self.topics[topic].count += 1

    def flush(self) -> None:
        """Close the open chunk, fsync, and rewrite metadata.yaml."""
        with naming(self.path):
            self._writer.flush()
            os.fsync(self._stream.fileno())
        self.write_metadata()

    def close(self) -> None:
        """Finish the MCAP file (summary) and write the final metadata.yaml."""
        if self._closed:
            return
        self._closed = True
        with naming(self.path):
            self._writer.add_metadata('rosbag2', {'serialized_metadata': _dump(self._info()), 'ROS_DISTRO': 'jazzy'})
            self._writer.finish()
            self._stream.flush()
            os.fsync(self._stream.fileno())
            self._stream.close()
        self.write_metadata()

    def _info(self) -> dict[str, Any]:
        return bag_information([*self.files, self.file], self.topics.values(), self.custom_data)

    def write_metadata(self) -> None:
        """Atomically (re)write metadata.yaml.

        Not fsynced: it is rewritten after every flush of the (fsynced) MCAP file.
        """
        write_bag_information(self.directory, self._info())

    def __enter__(self) -> 'BagWriter':
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
