"""``bag convert -i BAG -o OUTPUT_OPTIONS.yaml``: ``ros2 bag convert`` for what ``filter`` does.

The options file is rosbag2's: a mapping with ``output_bags``, a list of
output bags, each a mapping of rosbag2's StorageOptions and RecordOptions
keys. EBTS takes the subset that selects messages and keeps their bytes:

- ``uri`` (required): the new bag directory, relative to the working directory;
- ``storage_id``: ``mcap`` (the only storage EBTS writes);
- ``topics``, ``exclude_topics``: lists of topic names; ``all_topics`` (or
  rosbag2's older ``all``): every topic;
- ``start_time_ns``, ``end_time_ns``: log times in nanoseconds since the epoch,
  both included.

Any other key is refused by name before anything is written, rather than
ignored: a conversion that silently did less than asked would mislead. An
output bag that names no topics and is not ``all_topics: true`` is refused
too (rosbag2 would write an empty bag).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from ..recording.bag_files import BagError
from .selection import Selection

KNOWN_KEYS = frozenset(
    {'uri', 'storage_id', 'topics', 'exclude_topics', 'all_topics', 'all', 'start_time_ns', 'end_time_ns'}
)


@dataclass(frozen=True)
class OutputBag:
    """One entry of ``output_bags``: where to write, and which messages."""

    uri: Path
    selection: Selection


def _names(entry: dict[str, Any], key: str, where: str) -> tuple[str, ...]:
    value = entry.get(key, [])
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise BagError(f'{where}: {key} must be a list of topic names')
    return tuple(value)


def _time(entry: dict[str, Any], key: str, where: str) -> str | None:
    value = entry.get(key)
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int):
        raise BagError(f'{where}: {key} must be an integer (nanoseconds since the epoch), got {value!r}')
    return f'@{value}'


def _output_bag(entry: Any, where: str) -> OutputBag:
    if not isinstance(entry, dict):
        raise BagError(f'{where} must be a mapping with at least uri')
    unknown = sorted(str(k) for k in entry if k not in KNOWN_KEYS)
    if unknown:
        raise BagError(f'{where}: {", ".join(unknown)}: not supported (EBTS converts {", ".join(sorted(KNOWN_KEYS))})')
    uri = entry.get('uri')
    if not isinstance(uri, str) or not uri:
        raise BagError(f'{where}: uri (the new bag directory) is required')
    storage = entry.get('storage_id', 'mcap')
    if storage != 'mcap':
        raise BagError(f'{where}: storage_id {storage!r} is not supported: EBTS writes MCAP bags only')
    every = entry.get('all_topics', False) or entry.get('all', False)
    if not isinstance(every, bool):
        raise BagError(f'{where}: all_topics must be true or false')
    topics = _names(entry, 'topics', where)
    if not topics and not every:
        raise BagError(f'{where}: selects no topics (give topics: [...] or all_topics: true)')
    selection = Selection(
        () if every else topics,
        _names(entry, 'exclude_topics', where),
        _time(entry, 'start_time_ns', where),
        _time(entry, 'end_time_ns', where),
    )
    return OutputBag(Path(uri), selection)


def read_output_options(path: Path) -> list[OutputBag]:
    """The output bags of a rosbag2 output options file; BagError (one line) for anything it cannot honour."""
    try:
        document = yaml.safe_load(path.read_text())
    except OSError as exc:
        raise BagError(f'{path}: {exc.strerror}') from None
    except (yaml.YAMLError, UnicodeDecodeError) as exc:
        raise BagError(f'{path}: not YAML ({type(exc).__name__})') from None
    entries = document.get('output_bags') if isinstance(document, dict) else None
    if not isinstance(entries, list) or not entries:
        raise BagError(f'{path}: needs output_bags, a list of output bags (each with a uri)')
    outputs = [_output_bag(entry, f'{path}: output_bags[{i}]') for i, entry in enumerate(entries)]
    uris = [o.uri.resolve() for o in outputs]
    if len(set(uris)) != len(uris):
        raise BagError(f'{path}: two output bags have the same uri')
    return outputs
