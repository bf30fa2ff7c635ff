"""The suite does not hide failures: a hung test fails alone, and no test leaves processes or shared memory."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

from conftest import REPO

CONFTEST = '''
import importlib.util
import sys

sys.path.insert(0, {tests!r})
_spec = importlib.util.spec_from_file_location('ebts_suite_conftest', {tests!r} + '/conftest.py')
_suite = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_suite)
ros_env, procs = _suite.ros_env, _suite.procs   # the suite's own fixtures
'''

HUNG = '''
import time
from pathlib import Path

def test_hangs(procs, tmp_path):
    sleeper = procs.start(['sleep', '1000'], 'sleeper')
    Path({pidfile!r}).write_text(str(sleeper.pid))
    time.sleep(100)

def test_after_the_hung_one():
    pass
'''


def inner_session(folder: Path, tests: str, *options: str) -> subprocess.CompletedProcess:
    """Run ``tests`` (a test module's text) in a pytest session of their own, with the suite's fixtures."""
    (folder / 'conftest.py').write_text(CONFTEST.format(tests=str(REPO / 'tests')))
    (folder / 'test_inner.py').write_text(tests)
    argv = [sys.executable, '-m', 'pytest', '-c', str(REPO / 'pytest.ini'), '--rootdir', str(folder), *options]
    return subprocess.run([*argv, '-q', str(folder)], capture_output=True, text=True, timeout=120, cwd=folder)


def test_a_timeout_fails_one_test_and_its_processes_are_stopped(tmp_path):
    pidfile = tmp_path / 'sleeper.pid'
    result = inner_session(tmp_path, HUNG.format(pidfile=str(pidfile)), '--timeout', '3')
    assert '1 failed, 1 passed' in result.stdout, result.stdout[-3000:] + result.stderr[-2000:]
    pid = int(pidfile.read_text())
    deadline = time.monotonic() + 5
    while Path(f'/proc/{pid}').exists() and 'State:\tZ' not in Path(f'/proc/{pid}/status').read_text():
        assert time.monotonic() < deadline, f'the hung test left process {pid} running'
        time.sleep(0.1)
    assert not Path(f'/proc/{pid}').exists() or os.waitpid(pid, os.WNOHANG) is not None


KILLED = '''
import os
import signal
import time
from pathlib import Path

from ebts_ga.child_processes import installed_executable
from support.processes import wait_for
from support.shared_memory import SETTLE_S, orphaned_port_files, zombie_shared_memory

def test_kill9(procs):
    worker = procs.start([installed_executable('ebts_sim', 'worker')], 'worker')
    peer = procs.start([installed_executable('ebts_sim', 'worker'), '--ros-args', '-p', 'worker_id:=peer'], 'peer')
    wait_for(lambda: 'ready' in procs.output(worker) and 'ready' in procs.output(peer), 30, what='the workers')
    time.sleep(2)  # discovery: each writes to the other's shared-memory port
    os.kill(worker.pid, signal.SIGKILL)
    worker.wait()
    peer.send_signal(signal.SIGINT)  # the peer closes cleanly, its port still counted as used by the dead one
    peer.wait(20)
    time.sleep(SETTLE_S)
    orphans, zombies = orphaned_port_files(), zombie_shared_memory()
    Path({listing!r}).write_text('\\n'.join(zombies))
    assert orphans  # port segments that `fastdds shm clean` does not see
    assert set(zombies) > set(orphans)  # and the dead worker's own lock files

def test_next():
    pass
'''


def test_a_test_that_kills_with_9_leaves_no_shared_memory_behind(tmp_path):
    from support.shared_memory import SHM_DIR

    listing = tmp_path / 'left.txt'
    result = inner_session(tmp_path, KILLED.format(listing=str(listing)))
    assert '2 passed' in result.stdout, result.stdout[-3000:] + result.stderr[-2000:]
    left = listing.read_text().split()
    assert [name for name in left if (SHM_DIR / name).exists()] == [], f'of {len(left)} files the kill left'
