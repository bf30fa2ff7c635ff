#!/usr/bin/env python3
"""Whether two run directories hold the same evolution, bit for bit: ``scripts/same_run.py RUN_A RUN_B``.

For checking that a change of the code leaves results alone: run the same
command (same seed and run id) on two builds, then compare. It compares
``history.csv`` and ``best_table.json`` byte for byte, and every message
of the bags' deterministic topics, read by rosbags alone and compared field
by field, except what differs between any two runs: wall times (the
statistics' ``elapsed_s``, ``evals_per_s``, ``workers_alive`` and stamps)
and which worker simulated an individual (``worker_id``: shares follow the
workers' measured speed). Exit status 0 when they agree, 1 naming the first
difference.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import numpy as np
from rosbags.highlevel import AnyReader

TOPICS = ('/ebts/run_info', '/ebts/individuals', '/ebts/generation_stats', '/ebts/best_table')
VARYING = {'worker_id', 'elapsed_s', 'evals_per_s', 'workers_alive', 'stamp', 'created', 'hostname'}


def plain(value: Any) -> Any:
    """A rosbags message as nested dicts and lists, without the fields that vary between runs."""
    if hasattr(value, '__dataclass_fields__'):
        return {k: plain(getattr(value, k)) for k in value.__dataclass_fields__ if k not in VARYING}
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, list):
        return [plain(v) for v in value]
    return value


def messages(run: Path) -> dict[str, list[Any]]:
    """The deterministic topics' messages of a run's bag, in recorded order."""
    out: dict[str, list[Any]] = {t: [] for t in TOPICS}
    with AnyReader([run]) as reader:
        chosen = [c for c in reader.connections if c.topic in TOPICS]
        for connection, _, raw in reader.messages(connections=chosen):
            out[connection.topic].append(plain(reader.deserialize(raw, connection.msgtype)))
    return out


def difference(a: Path, b: Path) -> str:
    """'' when the runs agree, else the first difference."""
    for name in ('history.csv', 'best_table.json'):
        if (a / name).read_bytes() != (b / name).read_bytes():
            return f'{name} differs'
    ours, theirs = messages(a), messages(b)
    for topic in TOPICS:
        if len(ours[topic]) != len(theirs[topic]):
            return f'{topic}: {len(ours[topic])} messages against {len(theirs[topic])}'
        for k, (x, y) in enumerate(zip(ours[topic], theirs[topic], strict=True)):
            if x != y:
                fields = sorted(f for f in x if x[f] != y.get(f))
                return f'{topic} message {k} differs in {", ".join(fields)}'
    return ''


def main() -> int:
    """Entry point."""
    if len(sys.argv) != 3:
        print(__doc__.splitlines()[0], file=sys.stderr)
        return 2
    a, b = Path(sys.argv[1]), Path(sys.argv[2])
    try:
        found = difference(a, b)
    except (OSError, ValueError) as exc:  # a missing file, a bag that does not read
        print(f'same_run: error: {exc}', file=sys.stderr)
        return 1
    if found:
        print(f'different: {found}')
        return 1
    counts = {t: len(v) for t, v in messages(a).items()}
    print(f'same: history.csv, best_table.json and {sum(counts.values())} messages ({counts})')
    return 0


if __name__ == '__main__':
    sys.exit(main())
