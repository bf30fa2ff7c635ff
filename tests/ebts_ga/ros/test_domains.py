"""Every test gets its own ROS domain: held ids are never given; a process gives every free id before any again.

The reservations run in a child process: made in the test process, they would reorder the ids its ``ros_env``
fixture is given next (and the fixture checks that a test never gets the domain of a recent one).
"""

from __future__ import annotations

import json
import subprocess
import sys

from ebts_ga.ros.domains import FIRST_ID, LAST_ID

IDS = LAST_ID - FIRST_ID + 1

# Holds argv[1] reservations (default 1), as other processes would, prints their ids, and waits for stdin to close.
HOLDER = '''
import contextlib, sys
from ebts_ga.ros.domains import reserved_domain_id
with contextlib.ExitStack() as stack:
    held = [stack.enter_context(reserved_domain_id()) for _ in range(int(sys.argv[1]) if len(sys.argv) > 1 else 1)]
    print(' '.join(map(str, held)), flush=True)
    sys.stdin.read()
'''

# Reserves argv[1] times and prints the ids as JSON; with argv[2], waits for a line, then reserves that many more.
RESERVER = '''
import json, sys
from ebts_ga.ros.domains import reserved_domain_id

def reserve():
    with reserved_domain_id() as domain:
        return domain

print(json.dumps([reserve() for _ in range(int(sys.argv[1]))]), flush=True)
if len(sys.argv) > 2:
    sys.stdin.readline()
    print(json.dumps([reserve() for _ in range(int(sys.argv[2]))]), flush=True)
'''


def start(script: str, *args: object) -> subprocess.Popen[str]:
    argv = [sys.executable, '-c', script, *map(str, args)]
    return subprocess.Popen(argv, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)


def test_successive_reservations_of_one_process_differ_and_a_held_id_is_never_given():
    holder = start(HOLDER)
    try:
        held = int(holder.stdout.readline())
        given = json.loads(start(RESERVER, IDS - 1).communicate(timeout=60)[0])  # every other id once
    finally:
        holder.communicate('', timeout=10)
    assert held not in given
    assert len(set(given)) == len(given) == IDS - 1
    assert set(given) | {held} == set(range(FIRST_ID, LAST_ID + 1))


def test_an_id_busy_for_a_while_is_given_as_soon_as_it_is_free_before_any_other_again():
    holder = start(HOLDER, 10)
    try:
        busy = [int(d) for d in holder.stdout.readline().split()]
        reserver = start(RESERVER, IDS - len(busy), len(busy))
        while_busy = json.loads(reserver.stdout.readline())
    finally:
        holder.communicate('', timeout=10)
    once_free = json.loads(reserver.communicate('\n', timeout=60)[0])
    assert len(busy) == 10
    assert not set(busy) & set(while_busy)
    assert len(set(while_busy)) == len(while_busy)  # every free id once
    assert sorted(once_free) == sorted(busy)  # then the ids that were busy, before any id given above again
