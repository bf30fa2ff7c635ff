"""The CPU each test used, its own and its finished child processes', for the suite's summary.

The suite's wall time on 2 cores is bound by the CPU its tests use, more
than by their waits, so the summary names the files and tests that use the
most. A test's CPU is what its process and the children it reaped (with
theirs) used between its setup and its teardown: under pytest-xdist each
test process writes one line per test to a file of the session's directory,
and the process that controls the session sums them up.
"""

from __future__ import annotations

import contextlib
import os
import resource
import time
from collections import defaultdict
from collections.abc import Iterator
from pathlib import Path


def _cpu_s() -> float:
    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


@contextlib.contextmanager
def measured(directory: Path, nodeid: str) -> Iterator[None]:
    """Write ``nodeid``'s CPU and wall seconds over the block to this process's file in ``directory``."""
    cpu, wall = _cpu_s(), time.monotonic()
    try:
        yield
    finally:
        directory.mkdir(exist_ok=True)
        with open(directory / f'{os.getpid()}.tsv', 'a') as log:
            log.write(f'{_cpu_s() - cpu:.2f}\t{time.monotonic() - wall:.2f}\t{nodeid}\n')


def summary(directory: Path, top: int = 25) -> list[str]:
    """Lines that name the files and the tests that used the most CPU, and the total."""
    tests: list[tuple[float, float, str]] = []
    for path in sorted(directory.glob('*.tsv')):
        for line in path.read_text().splitlines():
            cpu, wall, nodeid = line.split('\t', 2)
            tests.append((float(cpu), float(wall), nodeid))
    if not tests:
        return []
    files: dict[str, list[float]] = defaultdict(lambda: [0.0, 0.0])
    for cpu, wall, nodeid in tests:
        file = files[nodeid.split('::')[0]]
        file[0] += cpu
        file[1] += wall
    lines = [f'CPU of the {len(tests)} tests: {sum(t[0] for t in tests):.1f} s (own and finished children); by file:']
    for name, (cpu, wall) in sorted(files.items(), key=lambda f: -f[1][0])[:top]:
        lines.append(f'{cpu:8.1f} s CPU {wall:8.1f} s wall  {name}')
    lines.append('by test:')
    for cpu, wall, nodeid in sorted(tests, reverse=True)[:top]:
        lines.append(f'{cpu:8.1f} s CPU {wall:8.1f} s wall  {nodeid}')
    return lines
