"""``bag check``: ``mcap doctor`` and ``mcap recover`` for rosbag2 bags, with every message decoded.

:func:`check_bag` lists every problem: the structure of each file (magic,
records, chunk CRCs, data and summary CRCs, schema and channel ids, summary
statistics; see :mod:`~ebts_ga.recording.mcap_scan`), whether every message
decodes with its recorded definition, and whether metadata.yaml agrees with
the files (file list, per-file and per-topic counts, types, start and
duration). Exit status, as ``mcap recover`` uses it: 0 nothing wrong,
3 something wrong but messages are readable (``--recover`` keeps them),
1 nothing usable.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

from ..recording.bag_files import Bag, BagMessage, UndecodableError
from ..recording.cdr import CdrError

OK, USABLE_WITH_LOSS, NOTHING_USABLE = 0, 3, 1


@dataclass
class CheckReport:
    """What ``check`` found."""

    problems: list[str] = field(default_factory=list)
    messages: int = 0  # readable messages
    undecodable: int = 0  # readable messages that do not decode
    files: int = 0
    damaged: set[int] = field(default_factory=set)  # positions (in bag order) of messages that fail their definition

    @property
    def status(self) -> int:
        """0, 3 or 1 (see the module docstring)."""
        if self.messages == 0 and self.problems:
            return NOTHING_USABLE
        return USABLE_WITH_LOSS if self.problems else OK


def _metadata_problems(bag: Bag, topic_counts: Counter[str]) -> Iterator[str]:
    if bag.directory is None:
        return
    if bag.metadata is None:
        yield bag.metadata_problem
        return
    info: dict[str, Any] = bag.metadata
    for name in bag.missing_files:
        yield f'metadata.yaml names {name}, which is not there'
    listed = [str(p) for p in info.get('relative_file_paths') or []]
    for path in bag.files:
        if path.name not in listed:
            yield f'metadata.yaml does not list {path.name}'
    files = {str(f.get('path')): f for f in info.get('files') or [] if isinstance(f, dict)}
    for path, scan in zip(bag.files, bag.scans, strict=True):
        entry = files.get(path.name)
        if entry is None:
            continue
        if int(entry.get('message_count', -1)) != len(scan.messages):
            said = entry.get('message_count')
            yield f'metadata.yaml says {path.name} holds {said} messages; it holds {len(scan.messages)}'
        if scan.messages:
            start = min(m.log_time for m in scan.messages)
            end = max(m.log_time for m in scan.messages)
            said_start = (entry.get('starting_time') or {}).get('nanoseconds_since_epoch')
            said_duration = (entry.get('duration') or {}).get('nanoseconds')
            if (said_start, said_duration) != (start, end - start):
                yield f'metadata.yaml gives {path.name} another start or duration than its messages have'
    said_total = info.get('message_count')
    if said_total is not None and int(said_total) != sum(topic_counts.values()):
        yield f'metadata.yaml counts {said_total} messages; the files hold {sum(topic_counts.values())}'
    for entry in info.get('topics_with_message_count') or []:
        meta = entry.get('topic_metadata') or {}
        name = str(meta.get('name'))
        if name not in bag.topics:
            yield f'metadata.yaml names topic {name}, which no file defines'
            continue
        if meta.get('type') != bag.topics[name].type_name:
            recorded = bag.topics[name].type_name
            yield f"metadata.yaml gives {name} the type {meta.get('type')}; the files record {recorded}"
        if int(entry.get('message_count', -1)) != topic_counts.get(name, 0):
            said, held = entry.get('message_count'), topic_counts.get(name, 0)
            yield f'metadata.yaml counts {said} messages on {name}; the files hold {held}'
    named = {(e.get('topic_metadata') or {}).get('name') for e in info.get('topics_with_message_count') or []}
    for name in bag.topics:
        if name not in named:
            yield f'metadata.yaml does not list topic {name}'


def check_bag(bag: Bag, progress: Any = None) -> CheckReport:
    """Every problem of ``bag``; ``progress`` (a tqdm-like object with ``update``) counts decoded messages."""
    report = CheckReport(files=len(bag.files))
    for path, scan in zip(bag.files, bag.scans, strict=True):
        report.problems += [f'{path.name}: {d}' for d in scan.defects]
    types: dict[str, set[str]] = {}
    for scan in bag.scans:
        for channel_id, channel in scan.channels.items():
            types.setdefault(channel.topic, set()).add(scan.type_of(channel_id))
    for topic, names in types.items():
        if len(names) > 1:
            report.problems.append(f'topic {topic} is recorded with several types: {", ".join(sorted(names))}')
    counts: Counter[str] = Counter()
    failures: dict[str, tuple[int, str]] = {}
    for position, m in enumerate(bag.messages()):
        counts[m.topic] += 1
        report.messages += 1
        try:
            m.schema.reader(m.data)
        except (CdrError, UndecodableError) as exc:
            report.undecodable += 1
            if isinstance(exc, CdrError):
                report.damaged.add(position)
            n, first = failures.get(m.topic, (0, str(exc)))
            failures[m.topic] = (n + 1, first)
        if progress is not None:
            progress.update(1)
    for topic, (n, first) in failures.items():
        report.problems.append(f'{n} of {counts[topic]} messages on {topic} do not decode (first: {first})')
    report.problems += list(_metadata_problems(bag, counts))
    return report


def recoverable(bag: Bag, report: CheckReport) -> Iterator[BagMessage]:
    """What ``--recover`` keeps: every readable message but those ``report`` found damaged.

    A message of a foreign encoding (nothing here decodes it) is kept as it is.
    """
    return (m for position, m in enumerate(bag.messages()) if position not in report.damaged)
