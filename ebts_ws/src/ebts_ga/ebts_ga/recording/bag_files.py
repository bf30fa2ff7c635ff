"""Opening what a user calls a bag: a run directory, a deployment bag, a rosbag2 directory or one .mcap file.

:func:`open_bag` finds the MCAP files (from ``metadata.yaml`` when it is
there and readable, else every ``*.mcap`` of the directory, in rosbag2's
``<name>_<k>`` order) and scans each with :func:`~.mcap_scan.scan_mcap`, so
a file cut by kill -9 reads up to its last complete chunk. Messages come
with their topic, type and file; :meth:`Bag.decode` turns one into plain
data with the definition recorded in the file itself (decoded by rosbags,
see :mod:`.cdr`; no ROS packages needed). Nothing here writes to the bag.
"""

from __future__ import annotations

import json
import os
import re
from collections.abc import Callable, Collection, Iterator
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import yaml

from ..ros import topic_names
from .cdr import CdrError, compiled
from .mcap_scan import ScannedFile, scan_mcap


class BagError(Exception):
    """Nothing usable at this path; the message says why in one line."""


class UndecodableError(ValueError):
    """A topic whose messages this tool cannot decode (not CDR with a ros2msg schema, nor JSON)."""


@dataclass(frozen=True)
class TopicSchema:
    """How a topic's messages are encoded, as the file that holds them says."""

    type_name: str
    schema_encoding: str
    schema_data: bytes
    message_encoding: str
    channel_metadata: tuple[tuple[str, str], ...] = ()

    @property
    def metadata(self) -> dict[str, str]:
        """The channel's metadata (offered_qos_profiles, topic_type_hash...)."""
        return dict(self.channel_metadata)

    @cached_property
    def decoder(self) -> Callable[[bytes], dict[str, Any]]:
        """Bytes -> plain data, found once per schema object (every message of a channel shares it)."""
        return self._decoders[0]

    @cached_property
    def reader(self) -> Callable[[bytes], Any]:
        """Bytes -> the message as its decoder reads it (rosbags' object for CDR): what ``bag check`` needs."""
        return self._decoders[1]

    @cached_property
    def _decoders(self) -> tuple[Callable[[bytes], dict[str, Any]], Callable[[bytes], Any]]:
        if self.message_encoding == 'cdr' and self.schema_encoding == 'ros2msg':
            try:
                codec = compiled(self.type_name, self.schema_data.decode('utf-8'))
            except (CdrError, UnicodeDecodeError) as exc:
                raise UndecodableError(f'the schema of {self.type_name} does not parse: {exc}') from None
            return codec.decode, codec.message
        if self.message_encoding == 'json':
            return _json_message, _json_message
        what = self.schema_encoding or 'no schema'
        raise UndecodableError(
            f"{self.type_name or 'a topic'}: {self.message_encoding!r} messages with {what!r} schemas "
            'cannot be decoded here (only CDR with ros2msg, and JSON)'
        )


@dataclass(slots=True)
class BagMessage:
    """One message of a bag, with where it came from."""

    topic: str
    schema: TopicSchema
    log_time: int
    publish_time: int
    sequence: int
    data: bytes
    file_index: int

    @property
    def type_name(self) -> str:
        """The message's type ('pkg/msg/Type')."""
        return self.schema.type_name


@dataclass
class Bag:
    """The files of a bag and what they hold; scanned on first use."""

    path: Path
    directory: Path | None
    files: list[Path]
    metadata: dict[str, Any] | None  # rosbag2_bagfile_information, when metadata.yaml reads
    metadata_problem: str = ''  # why metadata.yaml is not used ('' when it is)
    missing_files: list[str] = field(default_factory=list)  # named by metadata.yaml, not there
    progress: Callable[[int, int], None] | None = None  # called with (files scanned, files)

    @cached_property
    def scans(self) -> list[ScannedFile]:
        """Every file, scanned (in bag order)."""
        out = []
        for i, path in enumerate(self.files):
            try:
                out.append(scan_mcap(path))
            except OSError as exc:
                raise BagError(f'cannot read {path}: {exc.strerror}') from None
            if self.progress:
                self.progress(i + 1, len(self.files))
        return out

    def messages(self, topics: Collection[str] | None = None) -> Iterator[BagMessage]:
        """Every readable message (of ``topics``, if given), file by file, in file order."""
        for index, scan in enumerate(self.scans):
            chosen = {
                cid: (channel.topic, _topic_schema(scan, cid))
                for cid, channel in scan.channels.items()
                if topics is None or channel.topic in topics
            }
            for m in scan.messages:
                found = chosen.get(m.channel_id)
                if found is not None:
                    yield BagMessage(found[0], found[1], m.log_time, m.publish_time, m.sequence, m.data, index)

    @cached_property
    def start_ns(self) -> int:
        """Log time of the first message (0 for a bag without messages)."""
        return min((m.log_time for scan in self.scans for m in scan.messages), default=0)

    @cached_property
    def topics(self) -> dict[str, TopicSchema]:
        """Each topic and its encoding (from the first file that defines it), in first-seen order."""
        out: dict[str, TopicSchema] = {}
        for scan in self.scans:
            for cid, channel in scan.channels.items():
                out.setdefault(channel.topic, _topic_schema(scan, cid))
        return out

    @cached_property
    def custom_data(self) -> dict[str, str]:
        """rosbag2 custom data: metadata.yaml's, else the one the MCAP files carry."""
        if self.metadata and isinstance(self.metadata.get('custom_data'), dict):
            return {str(k): str(v) for k, v in self.metadata['custom_data'].items()}
        for scan in self.scans:
            found = recorded_custom_data(scan)
            if found is not None:
                return found
        return {}

    @property
    def kind(self) -> str:
        """'run' (an evolution's record), 'deployment' or 'other'."""
        topics = self.topics
        if 'ebts_run_id' in self.custom_data or topic_names.RUN_INFO in topics:
            return 'run'
        if 'ebts_deployment' in self.custom_data or topic_names.WORLD_EPISODE in topics:
            return 'deployment'
        return 'other'

    def decode(self, message: BagMessage) -> dict[str, Any]:
        """A message as plain data; CdrError if it does not decode, UndecodableError if it cannot be."""
        return message.schema.decoder(message.data)

    def topic_messages(self, topic: str) -> Iterator[BagMessage]:
        """The messages of one topic, in file order."""
        return self.messages({topic})

    def decoded(self, topic: str) -> list[dict[str, Any]]:
        """The messages of one topic that decode, as plain data (``bag check`` names the others)."""
        out = []
        for m in self.topic_messages(topic):
            try:
                out.append(self.decode(m))
            except (CdrError, UndecodableError):
                continue
        return out


def _topic_schema(scan: ScannedFile, channel_id: int) -> TopicSchema:
    channel = scan.channels[channel_id]
    schema = scan.schemas.get(channel.schema_id)
    return TopicSchema(
        schema.name if schema else '',
        schema.encoding if schema else '',
        bytes(schema.data) if schema else b'',
        channel.message_encoding,
        tuple(sorted(channel.metadata.items())),
    )


def recorded_custom_data(scan: ScannedFile) -> dict[str, str] | None:
    """The custom data of a file's rosbag2 metadata record (written when it was closed); None without one."""
    text = scan.metadata.get('rosbag2', {}).get('serialized_metadata')
    if not text:
        return None
    try:
        info = yaml.safe_load(text)
        return {str(k): str(v) for k, v in (info.get('custom_data') or {}).items()}
    except (yaml.YAMLError, AttributeError):
        return None


def _json_message(data: bytes) -> dict[str, Any]:
    try:
        value = json.loads(data)
    except ValueError as exc:
        raise CdrError(f'not JSON: {exc}') from None
    return value if isinstance(value, dict) else {'value': value}


def _file_order(path: Path) -> tuple[str, int, str]:
    match = re.fullmatch(r'(.*)_(\d+)\.mcap', path.name)
    return (match[1], int(match[2]), '') if match else (path.stem, -1, path.name)


def mcap_files(directory: Path) -> list[Path]:
    """The directory's .mcap files in rosbag2's order (``<name>_0.mcap``, ``<name>_1.mcap``, ...)."""
    return sorted((p for p in directory.glob('*.mcap') if p.is_file()), key=_file_order)


def read_metadata(directory: Path) -> tuple[dict[str, Any] | None, str]:
    """``directory``/metadata.yaml's rosbag2_bagfile_information, or None and why it is not usable."""
    path = directory / 'metadata.yaml'
    if not path.exists():
        return None, 'metadata.yaml is missing'
    try:
        info = yaml.safe_load(path.read_text())['rosbag2_bagfile_information']
        if not isinstance(info, dict):
            raise TypeError('not a mapping')
        return info, ''
    except (OSError, yaml.YAMLError, KeyError, TypeError, UnicodeDecodeError) as exc:
        return None, f'metadata.yaml does not read as rosbag2 metadata ({type(exc).__name__}: {exc})'


def open_bag(path: str | os.PathLike[str], progress: Callable[[int, int], None] | None = None) -> Bag:
    """The bag at ``path``: a directory with metadata.yaml and MCAP files, or one .mcap file.

    BagError (one line) when there is nothing to read there.
    """
    given = Path(path)
    if not given.exists():
        raise BagError(f'{given}: no such file or directory')
    if given.is_file() and given.name == 'metadata.yaml':
        given = given.parent
    if given.is_file():
        return Bag(given, None, [given], None, 'a single MCAP file (no metadata.yaml)', progress=progress)
    metadata, problem = read_metadata(given)
    present = mcap_files(given)
    files: list[Path] = []
    missing: list[str] = []
    if metadata is not None:
        for name in metadata.get('relative_file_paths') or []:
            candidate = given / str(name)
            if candidate.is_file():
                files.append(candidate)
            else:
                missing.append(str(name))
        files += [p for p in present if p not in files]  # written after the last metadata update
    else:
        files = present
    if not files:
        what = f'; {problem}' if problem else ''
        raise BagError(f'{given}: no MCAP files here{what}')
    return Bag(given, given, files, metadata, problem, missing, progress)
