"""Every test gets its own ROS domain: held ids are never given; a process gives every free id before any again."""

from __future__ import annotations

import subprocess
import sys

from ebts_ga.ros.domains import FIRST_ID, LAST_ID, PORT_BASE, reserved_domain_id

HOLDER = '''
import sys
from ebts_ga.ros.domains import reserved_domain_id
with reserved_domain_id() as domain:
    print(domain, flush=True)
    sys.stdin.read()
'''


def test_successive_reservations_of_one_process_differ_and_a_held_id_is_never_given():
    holder = subprocess.Popen([sys.executable, '-c', HOLDER], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        held = int(holder.stdout.readline())
        given = []
        for _ in range(LAST_ID - FIRST_ID):  # every other id once
            with reserved_domain_id() as domain:
                given.append(domain)
    finally:
        holder.communicate('', timeout=10)
    assert held not in given
    assert len(set(given)) == len(given) == LAST_ID - FIRST_ID
    assert set(given) | {held} == set(range(FIRST_ID, LAST_ID + 1))


# Holds the first ten free ids of a shuffled order by their ports, as other processes' reservations (or
# connections that took those ports from the ephemeral range) would, until its stdin closes.
PORT_HOLDER = '''
import random, socket, sys
held = []
for domain in random.sample(range(int(sys.argv[1]), int(sys.argv[2]) + 1), int(sys.argv[2]) - int(sys.argv[1]) + 1):
    lock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    try:
        lock.bind(('127.0.0.1', int(sys.argv[3]) + domain))
    except OSError:
        lock.close()
        continue
    held.append((domain, lock))
    if len(held) == 10:
        break
print(' '.join(str(domain) for domain, _ in held), flush=True)
sys.stdin.read()
'''


def reserve() -> int:
    with reserved_domain_id() as domain:
        return domain


def test_an_id_busy_for_a_while_is_given_as_soon_as_it_is_free_before_any_other_again():
    holder = subprocess.Popen(
        [sys.executable, '-c', PORT_HOLDER, str(FIRST_ID), str(LAST_ID), str(PORT_BASE)],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        busy = [int(d) for d in holder.stdout.readline().split()]
        while_busy = [reserve() for _ in range(LAST_ID - FIRST_ID + 1 - len(busy))]
    finally:
        holder.communicate('', timeout=10)
    once_free = [reserve() for _ in busy]
    assert len(busy) == 10
    assert not set(busy) & set(while_busy)
    assert len(set(while_busy)) == len(while_busy)  # every free id once
    assert sorted(once_free) == sorted(busy)  # then the ids that were busy, before any id given above again
