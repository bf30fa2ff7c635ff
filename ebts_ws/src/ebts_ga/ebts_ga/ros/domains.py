"""ROS_DOMAIN_ID reservation for tests and benchmarks, bound to loopback only.

The ros-jazzy-domain-coordinator package reserves a domain by binding TCP port
32768 + id on *every* interface; EBTS binds nothing outside loopback, so this
does the same on 127.0.0.1 (a reservation made by either one still excludes
the other on this machine).
"""

from __future__ import annotations

import contextlib
import itertools
import os
import random
import socket
from collections.abc import Iterator

PORT_BASE = 32768
FIRST_ID, LAST_ID = 1, 100  # 101..232 are valid too, but keep clear of user domains

# Each process gives the free id it gave least recently (those never given in
# its own shuffled order), so two processes rarely collide, and one process
# gives out every free id once before any again: a test never inherits the
# domain (and stray participants) of a recent one. An id that is busy for a
# moment (another process's reservation, or a TCP port of the ephemeral range
# taken by a connection) is given as soon as it is free again, instead of
# only in the next round as a fixed walk would, which then repeated an id
# after fewer than 100 reservations.
_ORDER = list(range(FIRST_ID, LAST_ID + 1))
random.Random(os.getpid()).shuffle(_ORDER)
_last_given: dict[int, int] = {}  # id -> number of this process's reservation that last gave it
_reservations = itertools.count(1)


@contextlib.contextmanager
def reserved_domain_id() -> Iterator[int]:
    """Yield a ROS_DOMAIN_ID no other process on this machine holds until exit, and this one not lately."""
    for domain in sorted(_ORDER, key=lambda d: _last_given.get(d, 0)):  # stable: the never given keep their order
        lock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        try:
            lock.bind(('127.0.0.1', PORT_BASE + domain))
        except OSError:
            lock.close()
            continue
        _last_given[domain] = next(_reservations)
        try:
            yield domain
        finally:
            lock.close()
        return
    raise RuntimeError('no free ROS_DOMAIN_ID in 1..100')
