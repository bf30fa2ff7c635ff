"""Start real processes for tests and stop exactly those, by PID."""

from __future__ import annotations

import os
import signal
import subprocess
import time
from collections.abc import Sequence
from pathlib import Path

from ebts_ga.child_processes import die_with_parent


class ProcessGroup:
    """The processes one test started; ``stop_all`` ends each by its PID."""

    def __init__(self, env: dict[str, str], log_dir: Path):
        self.env = env
        self.log_dir = log_dir
        self.procs: list[subprocess.Popen] = []

    def start(self, argv: Sequence[str], name: str, **kwargs) -> subprocess.Popen:
        """Start ``argv`` with the test's environment; output goes to ``<name>.log``.

        The process dies with the test process, whatever kills it (PR_SET_PDEATHSIG, kept across exec).
        """
        log = open(self.log_dir / f'{name}.log', 'wb')
        proc = subprocess.Popen(
            list(argv),
            env=kwargs.pop('env', self.env),
            stdout=log,
            stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL,
            preexec_fn=kwargs.pop('preexec_fn', die_with_parent),
            **kwargs,
        )
        proc.log_path = self.log_dir / f'{name}.log'  # type: ignore[attr-defined]
        self.procs.append(proc)
        return proc

    @staticmethod
    def output(proc: subprocess.Popen) -> str:
        """What a process started by ``start`` has written so far."""
        return Path(proc.log_path).read_text(errors='replace')  # type: ignore[attr-defined]

    def stop_all(self, timeout: float = 10.0) -> None:
        """SIGINT every live process, then SIGKILL what is left after ``timeout``."""
        for proc in self.procs:
            if proc.poll() is None:
                try:
                    os.kill(proc.pid, signal.SIGCONT)
                    os.kill(proc.pid, signal.SIGINT)
                except ProcessLookupError:
                    pass
        deadline = time.monotonic() + timeout
        for proc in self.procs:
            try:
                proc.wait(max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()


def bare_environment() -> dict[str, str]:
    """A new login shell's environment: no ROS, no venv, no workspace."""
    return {'HOME': os.environ.get('HOME', '/root'), 'PATH': '/usr/local/bin:/usr/bin:/bin', 'LANG': 'C.UTF-8'}


def wait_for(predicate, timeout: float, interval: float = 0.1, what: str = 'condition'):
    """Poll ``predicate`` until it returns a truthy value or ``timeout`` passes."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(interval)
    raise TimeoutError(f'timed out after {timeout:.0f} s waiting for {what}')


def children_of(pid: int) -> list[int]:
    """PIDs of the live processes whose parent is ``pid`` (read from /proc)."""
    found = []
    for entry in Path('/proc').iterdir():
        if not entry.name.isdigit():
            continue
        try:
            status = (entry / 'status').read_text()
        except OSError:
            continue
        fields = dict(line.split(':\t', 1) for line in status.splitlines() if ':\t' in line)
        if int(fields.get('PPid', '0')) == pid and not fields.get('State', '').startswith('Z'):
            found.append(int(entry.name))
    return found


def gone(pids: list[int]) -> bool:
    """Whether every one of these processes has ended (a zombie awaiting its reaper counts as ended)."""
    for pid in pids:
        try:
            state = Path(f'/proc/{pid}/status').read_text()
        except OSError:
            continue
        if 'State:\tZ' not in state:
            return False
    return True
