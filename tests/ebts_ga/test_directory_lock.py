"""One owner per directory: a second is refused with the holder's name, a killed owner leaves no stale lock."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import textwrap

import pytest

from ebts_ga.run.directory_lock import DirectoryInUseError, DirectoryLock

HOLD = textwrap.dedent(
    """
    import sys, time
    from ebts_ga.run.directory_lock import DirectoryLock
    lock = DirectoryLock.acquire(sys.argv[1], 'test holder')
    child = 0
    if len(sys.argv) > 2:  # a child (spawned keeping every inheritable descriptor) that outlives the release
        import os
        child = os.posix_spawn(sys.executable, [sys.executable, '-c', 'import time; time.sleep(60)'], os.environ)
        lock.release()
    print('held', child, flush=True)
    time.sleep(60)
    """
)


def holder(directory, *extra) -> tuple[subprocess.Popen, int]:
    """A process that holds the lock (or, with ``extra``, held it while it spawned a child); and that child."""
    proc = subprocess.Popen([sys.executable, '-c', HOLD, str(directory), *extra], stdout=subprocess.PIPE, text=True)
    assert proc.stdout is not None
    said, child = proc.stdout.readline().split()
    assert said == 'held'
    return proc, int(child)


def test_a_second_owner_is_refused_with_the_holders_pid_and_host_until_the_first_releases(tmp_path):
    first = DirectoryLock.acquire(tmp_path, 'coordinator')
    with pytest.raises(DirectoryInUseError) as refused:
        DirectoryLock.acquire(tmp_path, 'coordinator')
    assert f'{tmp_path} is in use by coordinator pid {os.getpid()} on {socket.gethostname()} (since ' in str(
        refused.value
    )
    first.release()
    assert not first.held
    DirectoryLock.acquire(tmp_path, 'coordinator').release()


def test_a_killed_owner_leaves_no_stale_lock(tmp_path):
    proc, _ = holder(tmp_path)
    try:
        with pytest.raises(DirectoryInUseError, match=f'test holder pid {proc.pid} '):
            DirectoryLock.acquire(tmp_path, 'coordinator')
    finally:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(10)
    DirectoryLock.acquire(tmp_path, 'coordinator').release()  # at once, although the lock file says otherwise


def test_a_child_of_the_owner_does_not_inherit_the_lock(tmp_path):
    proc, child = holder(tmp_path, 'with a child')
    try:
        DirectoryLock.acquire(tmp_path, 'coordinator').release()  # released by its owner; its child holds nothing
    finally:
        os.kill(child, signal.SIGKILL)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(10)
