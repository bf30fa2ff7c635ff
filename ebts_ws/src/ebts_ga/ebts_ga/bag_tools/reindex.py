"""``bag reindex``: rebuild a bag directory's metadata.yaml from its MCAP files, as ``ros2 bag reindex`` does.

The files are the directory's ``*.mcap`` in rosbag2's order, whatever the old
metadata.yaml says (it may be missing, cut or wrong). Each is scanned as
``check`` scans it, so a file cut by kill -9 counts the messages up to its
last complete chunk. Topics take their type from the schema, and their QoS
and type hash from the channel's metadata. Custom data (an EBTS run's id,
for instance) comes from the files' rosbag2 record, else from the old
metadata.yaml when that still reads. metadata.yaml is the one file written.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ..recording.bag_files import Bag, BagError, mcap_files, read_metadata, recorded_custom_data
from ..recording.bag_writer import FileInfo, QosInfo, TopicInfo, bag_information, write_bag_information


@dataclass(frozen=True)
class Reindexed:
    """What ``reindex`` wrote, and what it could not use."""

    files: int
    messages: int
    topics: int
    skipped: tuple[str, ...]  # files that are not MCAP at all
    damaged: tuple[str, ...]  # 'file: defect' for files read only in part


def reindex(directory: Path) -> Reindexed:
    """Rewrite ``directory``/metadata.yaml from its MCAP files; BagError (one line) when there is nothing to index."""
    if not directory.is_dir():
        what = 'reindex takes a bag directory' if directory.exists() else 'no such file or directory'
        raise BagError(f'{directory}: {what}')
    present = mcap_files(directory)
    if not present:
        raise BagError(f'{directory}: no MCAP files here')
    old, _ = read_metadata(directory)
    scans = Bag(directory, directory, present, None).scans
    files: list[FileInfo] = []
    topics: dict[str, TopicInfo] = {}
    skipped: list[str] = []
    damaged: list[str] = []
    custom: dict[str, str] | None = None
    for path, scan in zip(present, scans, strict=True):
        if not scan.is_mcap:
            skipped.append(path.name)
            continue
        damaged += [f'{path.name}: {d}' for d in scan.defects if d.lost]
        info = FileInfo(path.name)
        for cid, channel in scan.channels.items():  # topics declared without messages are listed too
            if channel.topic not in topics:
                meta = channel.metadata
                qos = QosInfo.from_channel(meta.get('offered_qos_profiles', ''))
                topics[channel.topic] = TopicInfo(
                    channel.topic, scan.type_of(cid), qos, type_hash=meta.get('topic_type_hash', '')
                )
        for m in scan.messages:
            info.count(m.log_time)
            topics[scan.channels[m.channel_id].topic].count += 1
        files.append(info)
        custom = custom if custom is not None else recorded_custom_data(scan)
    if not files:
        raise BagError(f'{directory}: none of its .mcap files is an MCAP file ({", ".join(skipped)})')
    if custom is None:
        kept = old.get('custom_data') if old else None
        custom = {str(k): str(v) for k, v in kept.items()} if isinstance(kept, dict) else {}
    write_bag_information(directory, bag_information(files, topics.values(), custom))
    return Reindexed(len(files), sum(f.message_count for f in files), len(topics), tuple(skipped), tuple(damaged))
