"""Several hosts for real: network namespaces on a bridge, each with its own /dev/shm, private 10.x addresses.

The coordinator runs in one namespace and a worker in each of two others;
they know each other only through ``EBTS_DDS_PEERS`` (unicast discovery):
there is no multicast route, and no process joins a multicast group. The run
must give the in-process history, and each process's sockets must be bound
to its own host's address only. As README's recipe says, the run is signed
(``EBTS_AUTH_KEY_FILE``).
"""

from __future__ import annotations

import os
import subprocess
from dataclasses import dataclass
from pathlib import Path

import pytest

from support.processes import ProcessGroup, wait_for
from support.runs import history, read_bag, reference_history, ros_args, run_budget, simulated_by, wait_done
from support.sockets import bound_sockets

ALL_HOSTS_GROUP = '010000E0'  # 224.0.0.1 as /proc/net/igmp writes it: every IPv4 interface is in it


def ip(*args: str) -> None:
    subprocess.run(['ip', *args], check=True, capture_output=True, text=True, timeout=10)


@dataclass
class Hosts:
    """Namespaces ``<tag>h0``.. on bridge ``<tag>br``, host i at 10.231.<net>.<i+1>."""

    tag: str
    net: int
    count: int

    def namespace(self, i: int) -> str:
        return f'{self.tag}h{i}'

    def address(self, i: int) -> str:
        return f'10.231.{self.net}.{i + 1}'

    def up(self) -> None:
        ip('link', 'add', f'{self.tag}br', 'type', 'bridge')
        ip('link', 'set', f'{self.tag}br', 'up')
        for i in range(self.count):
            ns, veth = self.namespace(i), f'{self.tag}v{i}'
            ip('netns', 'add', ns)
            ip('link', 'add', veth, 'type', 'veth', 'peer', 'name', 'eth0', 'netns', ns)
            ip('link', 'set', veth, 'master', f'{self.tag}br')
            ip('link', 'set', veth, 'up')
            ip('-n', ns, 'link', 'set', 'lo', 'up')
            ip('-n', ns, 'addr', 'add', f'{self.address(i)}/24', 'dev', 'eth0')
            ip('-n', ns, 'link', 'set', 'eth0', 'up')

    def down(self) -> None:
        for i in range(self.count):
            subprocess.run(['ip', 'netns', 'del', self.namespace(i)], capture_output=True, timeout=10)
        subprocess.run(['ip', 'link', 'del', f'{self.tag}br'], capture_output=True, timeout=10)

    def argv(self, i: int, argv: list[str]) -> list[str]:
        """``argv`` on host i: its network namespace and a /dev/shm of its own (no shared memory across hosts)."""
        script = 'mount -t tmpfs tmpfs /dev/shm && exec "$@"'
        return ['ip', 'netns', 'exec', self.namespace(i), 'unshare', '--mount', 'sh', '-c', script, 'sh', *argv]


@pytest.fixture
def hosts():
    assert os.geteuid() == 0, 'the multi-host tests need root (network namespaces)'
    found = Hosts(f'eb{os.getpid() % 100000}', os.getpid() % 200 + 20, 3)
    found.down()  # what a killed earlier session of this PID left
    found.up()
    yield found
    found.down()


def multicast_groups(pid: int) -> set[str]:
    """The IPv4 multicast groups joined in the network namespace of ``pid`` (besides all-hosts)."""
    groups = set()
    for line in Path(f'/proc/{pid}/net/igmp').read_text().splitlines():
        fields = line.split()
        if fields and len(fields[0]) == 8 and fields[0] != ALL_HOSTS_GROUP:
            groups.add(fields[0])
    return groups


@pytest.mark.reference(3, 4)
def test_a_coordinator_and_two_workers_on_three_hosts_by_unicast_peers(ros_env, tmp_path, hosts):
    env = dict(ros_env)
    env['EBTS_DDS_PEERS'] = ','.join(hosts.address(i) for i in range(3))
    keygen = subprocess.run(['ros2', 'run', 'ebts_ga', 'keygen', str(tmp_path / 'keys' / 'run.key')], env=env)
    assert keygen.returncode == 0
    env['EBTS_AUTH_KEY_FILE'] = str(tmp_path / 'keys' / 'run.key')  # README's recipe: peers and a key
    procs = ProcessGroup(env, tmp_path)
    try:
        workers = [
            procs.start(
                hosts.argv(i, ['ros2', 'run', 'ebts_sim', 'worker', *ros_args({'worker_id': f'h{i}'})]), f'w{i}'
            )
            for i in (1, 2)
        ]
        params = {
            'progress': False,
            'generations': 4,
            'seed': 3,
            'workers': 0,
            'min_workers': 2,
            'output_dir': str(tmp_path / 'runs'),
            'run_id': 'hosts',
        }
        coordinator = procs.start(hosts.argv(0, ['ros2', 'run', 'ebts_ga', 'coordinator', *ros_args(params)]), 'c')
        run_dir = tmp_path / 'runs' / 'hosts'
        wait_for(lambda: (run_dir / 'checkpoint.json').exists(), run_budget(1), what='the first generation')
        for i, proc in enumerate([coordinator, *workers]):
            addresses = {s.address for s in bound_sockets(proc.pid) if s.proto.startswith('udp') and s.port}
            assert addresses == {hosts.address(i)}, (i, addresses)  # its own host's address, nothing else
            assert multicast_groups(proc.pid) == set(), i  # discovery by unicast only
        wait_done(procs, coordinator, timeout=run_budget(4))
        assert history(run_dir) == reference_history(3, 4)
        bag = read_bag(run_dir)
        assert simulated_by(bag['/ebts/individuals']) == {'h1', 'h2'}
        assert bag['/ebts/run_info'][0].signature.size == 32
        assert 'traffic signed with key' in procs.output(coordinator)
        assert 'no auth_key_file is set' not in procs.output(coordinator)
    finally:
        procs.stop_all()
