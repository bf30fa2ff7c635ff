"""Writing a selection of a bag's messages as a new, complete bag (``filter`` and ``check --recover``).

Messages are copied byte for byte with their recorded schemas, channel
metadata (QoS, type hash), times and sequence numbers; the output is one MCAP
file ``<OUT>/<OUT name>_0.mcap`` and a metadata.yaml, as rosbag2 names them.
The output directory must be new (or empty) and must not be the input.
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from pathlib import Path

from ..recording.bag_files import Bag, BagError, BagMessage
from ..recording.bag_writer import BagWriter, QosInfo


def _qos(bag: Bag, message: BagMessage) -> QosInfo:
    offered = message.schema.metadata.get('offered_qos_profiles')
    if offered:
        return QosInfo.from_channel(offered)
    for entry in (bag.metadata or {}).get('topics_with_message_count') or []:
        meta = entry.get('topic_metadata', {}) if isinstance(entry, dict) else {}
        if meta.get('name') == message.topic:
            profiles = meta.get('offered_qos_profiles')
            return QosInfo.from_metadata(profiles[0] if isinstance(profiles, list) and profiles else {})
    return QosInfo()


def check_output(bag: Bag, out: Path) -> None:
    """BagError unless ``out`` is a new or empty directory outside the input bag."""
    source = (bag.directory or bag.path).resolve()
    target = out.resolve()
    if target == source or source in target.parents or target in bag.path.resolve().parents:
        raise BagError(f'{out}: the output must not be the input bag or inside it')
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise BagError(f'{out} exists and is not an empty directory')


def write_selection(bag: Bag, out: str | os.PathLike[str], messages: Iterable[BagMessage]) -> int:
    """Write ``messages`` (of ``bag``) as a new bag at ``out``; returns how many were written."""
    out = Path(out)
    check_output(bag, out)
    try:
        writer = BagWriter(out, out.name, custom_data=bag.custom_data, canonical=False)
    except OSError as exc:
        raise BagError(f'cannot write {out}: {exc.strerror}') from None
    count = 0
    with writer:
        for m in messages:
            schema = m.schema
            writer.add_topic(
                m.topic,
                schema.type_name,
                _qos(bag, m),
                definition=schema.schema_data,
                schema_encoding=schema.schema_encoding,
                message_encoding=schema.message_encoding,
                channel_metadata=schema.metadata,
            )
            writer.write_serialized(m.topic, m.data, m.log_time, m.publish_time, m.sequence)
            count += 1
    return count
