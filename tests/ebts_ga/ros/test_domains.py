"""Every test gets its own ROS domain: held ids are never given, and one process walks through all ids."""

from __future__ import annotations

import subprocess
import sys

from ebts_ga.ros.domains import FIRST_ID, LAST_ID, reserved_domain_id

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
