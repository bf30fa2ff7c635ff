"""Reading back what a run's MCAP file holds, even when its writer was killed.

``read_messages`` walks the file record by record (no summary needed) and
stops at the first damaged or missing record, so a file cut off by kill -9
yields every message of its complete chunks. ``surviving_messages`` filters them, so that such a
file can be rewritten complete (summary included) with only the messages a
predicate accepts -- the coordinator keeps those of complete generations
before it resumes a run.
"""

from __future__ import annotations

import importlib
import os
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

from mcap.exceptions import McapError
from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader
from rclpy.serialization import deserialize_message


@dataclass(frozen=True)
class RecordedMessage:
    """One message of a bag file."""

    topic: str
    type_name: str
    log_time_ns: int
    data: bytes

    def decode(self) -> Any:
        """The message as a ROS message object."""
        return deserialize_message(self.data, message_class(self.type_name))


def message_class(type_name: str) -> type:
    """The Python class of a ROS message type named 'pkg/msg/Type'."""
    package, kind, name = type_name.split('/')
    return getattr(importlib.import_module(f'{package}.{kind}'), name)


def read_messages(path: str | os.PathLike[str]) -> Iterator[RecordedMessage]:
    """Every readable message of an MCAP file, in file order (tolerates a cut-off tail)."""
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    with open(path, 'rb') as stream:
        reader = StreamReader(stream, skip_magic=False, emit_chunks=False, validate_crcs=True)
        try:
            for record in reader.records:
                if isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    channels[record.id] = record
                elif isinstance(record, Message):
                    channel = channels[record.channel_id]
                    yield RecordedMessage(channel.topic, schemas[channel.schema_id].name, record.log_time, record.data)
        except (McapError, EOFError, ValueError, KeyError, OSError):
            return  # the rest of the file is missing or damaged


def surviving_messages(path: str | os.PathLike[str], keep: Callable[[RecordedMessage], bool]) -> list[RecordedMessage]:
    """The readable messages of a (possibly cut-off) file that ``keep`` accepts."""
    return [m for m in read_messages(path) if keep(m)]
