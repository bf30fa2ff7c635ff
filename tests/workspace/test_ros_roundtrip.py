"""An ebts_msgs message crosses DDS between two real processes, on loopback only."""

from __future__ import annotations

import sys
from pathlib import Path

from support.processes import wait_for
from support.sockets import bound_sockets

NODE = str(Path(__file__).resolve().parents[1] / 'support' / 'roundtrip_node.py')


def test_genome_round_trips_between_processes_on_loopback_only(procs):
    echo = procs.start([sys.executable, NODE, 'echo'], 'echo')
    ping = procs.start([sys.executable, NODE, 'ping', '5'], 'ping')
    wait_for(lambda: 'ROUNDTRIP_OK' in procs.output(ping) or ping.poll() is not None, timeout=40, what='the round trip')
    assert 'ROUNDTRIP_OK' in procs.output(ping), procs.output(ping)
    # both processes are alive and hold their DDS sockets now
    assert echo.poll() is None and ping.poll() is None
    for proc in (echo, ping):
        sockets = bound_sockets(proc.pid)
        assert sockets, 'a DDS participant binds UDP sockets; none were found'
        outside = [s for s in sockets if not s.is_loopback]
        assert not outside, f'pid {proc.pid} bound non-loopback sockets: {outside}'
    assert ping.wait(timeout=20) == 0
