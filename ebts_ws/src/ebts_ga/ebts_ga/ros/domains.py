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


@contextlib.contextmanager
def reserved_domain_id() -> Iterator[int]:
    """Yield a ROS_DOMAIN_ID no other test on this machine holds until exit."""
    ids = list(range(FIRST_ID, LAST_ID + 1))
    random.Random(os.getpid()).shuffle(ids)
    for domain in ids:
        lock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        try:
            lock.bind(('127.0.0.1', PORT_BASE + domain))
        except OSError:
            lock.close()
            continue
        try:
            yield domain
        finally:
            lock.close()
        return
    raise RuntimeError('no free ROS_DOMAIN_ID in 1..100')
