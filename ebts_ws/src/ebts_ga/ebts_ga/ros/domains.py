"""ROS_DOMAIN_ID reservation for tests and benchmarks, bound to loopback only.

The ros-jazzy-domain-coordinator package reserves a domain by binding TCP port
32768 + id on *every* interface; EBTS binds nothing outside loopback, so this
does the same on 127.0.0.1 (a reservation made by either one still excludes
the other on this machine).
"""

from __future__ import annotations

import contextlib
import os
import random
import socket
from collections.abc import Iterator

PORT_BASE = 32768
FIRST_ID, LAST_ID = 1, 100  # 101..232 are valid too, but keep clear of user domains

# Each process walks its own shuffled round of the ids, so two processes
# rarely collide and one process gives out every id once before any again:
# a test never inherits the domain (and stray participants) of the last one.
_ORDER = list(range(FIRST_ID, LAST_ID + 1))
random.Random(os.getpid()).shuffle(_ORDER)
_next = [0]  # position in _ORDER where the next reservation starts looking


@contextlib.contextmanager
def reserved_domain_id() -> Iterator[int]:
    """Yield a ROS_DOMAIN_ID no other process on this machine holds until exit, and this one not lately."""
    for step in range(len(_ORDER)):
        position = (_next[0] + step) % len(_ORDER)
        domain = _ORDER[position]
        lock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        try:
            lock.bind(('127.0.0.1', PORT_BASE + domain))
        except OSError:
            lock.close()
            continue
        _next[0] = position + 1
        try:
            yield domain
        finally:
            lock.close()
        return
    raise RuntimeError('no free ROS_DOMAIN_ID in 1..100')
