"""Simulator worker processes a coordinator starts on its own machine (``workers`` parameter)."""

from __future__ import annotations

import secrets
import subprocess
from pathlib import Path

from ..child_processes import (
    ExecutableNotFoundError,
    installed_executable,
    interrupt_children,
    start_child,
    stop_children,
)


class LocalWorkerError(RuntimeError):
    """Local workers cannot be started here; the message says why."""


def worker_executable() -> str:
    """Path of the installed ``ebts_sim worker`` executable, found through the ament index as ``ros2 run`` does.

    ebts_ga never imports ebts_sim: a coordinator-only host (``workers:=0``)
    needs neither it nor PyBullet.
    """
    try:
        return installed_executable('ebts_sim', 'worker')
    except ExecutableNotFoundError as exc:
        raise LocalWorkerError(f'local workers need {exc} (use workers:=0 and start workers on another host)') from None


class LocalWorkers:
    """Starts ``count`` workers, which die with the coordinator however it ends, and stops exactly those, by PID."""

    def __init__(self, count: int, run_id: str, log_dir: Path, executable: str = '', auth_key_file: str = ''):
        self.procs: list[tuple[str, subprocess.Popen[bytes]]] = []
        if count <= 0:
            return
        exe = executable or worker_executable()
        log_dir.mkdir(parents=True, exist_ok=True)
        session = secrets.token_hex(3)  # ids unique per coordinator session: a resumed run's workers are new ones
        for i in range(count):
            worker_id = f'{run_id}-{session}-local{i}'
            argv = [exe, '--ros-args', '-p', f'worker_id:={worker_id}', '-r', f'__node:=ebts_worker_local{i}']
            if auth_key_file:  # the coordinator's key, however it was given
                argv += ['-p', f'auth_key_file:={auth_key_file}']
            proc = start_child(argv, log_dir / f'worker{i}.log')  # dies with the coordinator, even on kill -9
            self.procs.append((worker_id, proc))

    def exited(self) -> list[tuple[str, int]]:
        """(worker id, exit status) of local workers that ended, each reported once."""
        gone = [(w, p) for w, p in self.procs if p.poll() is not None]
        self.procs = [(w, p) for w, p in self.procs if p.poll() is None]
        return [(w, p.returncode) for w, p in gone]

    def interrupt(self) -> None:
        """SIGINT every worker without waiting: they end while the coordinator writes its outputs."""
        interrupt_children(proc for _, proc in self.procs)

    def stop(self, timeout: float = 10.0) -> None:
        """SIGINT every worker, wait, then SIGKILL the ones still running."""
        stop_children((proc for _, proc in self.procs), timeout)
        self.procs = []
