"""Starting child processes that die with their parent, whatever kills the parent (Linux)."""

from __future__ import annotations

import ctypes
import os
import signal
import subprocess
import time
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import IO, Any

from ament_index_python.packages import PackageNotFoundError, get_package_prefix

PR_SET_PDEATHSIG = 1
_libc = ctypes.CDLL(None, use_errno=True)


class ExecutableNotFoundError(RuntimeError):
    """An EBTS executable is not installed here; the message names the package or the path."""


def executable_paths(package: str) -> list[str]:
    """Every executable file under ``<prefix>/lib/<package>``, as ros2run lists them; PackageNotFoundError."""
    base = os.path.join(get_package_prefix(package), 'lib', package)
    found = []
    for dirpath, dirnames, filenames in os.walk(base):
        dirnames[:] = sorted(d for d in dirnames if not d.startswith('.'))
        for filename in sorted(filenames):
            path = os.path.join(dirpath, filename)
            if os.access(path, os.X_OK):
                found.append(path)
    return found


def matching_executables(package: str, name: str) -> list[str]:
    """The executables named ``name`` of ``package``, found as ``ros2 run`` finds them; PackageNotFoundError."""
    return [p for p in executable_paths(package) if os.path.basename(p) == name]


def installed_executable(package: str, name: str) -> str:
    """The path of an installed executable, found as ``ros2 run`` finds it; ExecutableNotFoundError if none."""
    try:
        matches = matching_executables(package, name)
    except PackageNotFoundError:
        raise ExecutableNotFoundError(f"the package '{package}' is not installed here") from None
    if not matches:
        raise ExecutableNotFoundError(f"no executable {name} in the package '{package}'")
    return matches[0]


def die_with_parent(sig: int = signal.SIGKILL) -> None:
    """In a child between fork and exec: ask the kernel to send it ``sig`` when its parent dies (even by kill -9).

    SIGKILL unless the child must first end children of its own (a shell that traps the signal).
    """
    _libc.prctl(PR_SET_PDEATHSIG, sig, 0, 0, 0)


def on_core(core: int) -> Callable[[], None]:
    """A child's set-up between fork and exec: die with its parent (:func:`die_with_parent`), run on ``core`` only."""

    def setup() -> None:
        die_with_parent()
        os.sched_setaffinity(0, {core})

    return setup


def start_child(
    argv: Sequence[str],
    log: Path | None = None,
    env: dict[str, str] | None = None,
    preexec: Callable[[], None] = die_with_parent,
) -> subprocess.Popen[bytes]:
    """Start ``argv`` as a child that dies with this process; stdout and stderr go to ``log`` if given."""
    out: IO[Any] | int = subprocess.DEVNULL
    if log is not None:
        out = open(log, 'ab')
    try:
        return subprocess.Popen(
            list(argv), stdout=out, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL, env=env, preexec_fn=preexec
        )
    finally:
        if log is not None and not isinstance(out, int):
            out.close()


def run_child(
    argv: Sequence[str], env: dict[str, str] | None = None, timeout: float | None = None
) -> subprocess.CompletedProcess[str]:
    """Run ``argv`` to its end as a child that dies with this process; its output is captured as text.

    ``subprocess.run`` with PR_SET_PDEATHSIG: a kill -9 of this process ends the child too. On
    ``timeout`` the child is killed and ``subprocess.TimeoutExpired`` raised.
    """
    return subprocess.run(
        list(argv),
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
        stdin=subprocess.DEVNULL,
        preexec_fn=die_with_parent,
    )


def interrupt_children(procs: Iterable[subprocess.Popen[bytes]]) -> None:
    """SIGINT every child still running (a Ctrl-C: each ends cleanly, in its own time)."""
    for proc in procs:
        if proc.poll() is None:
            try:
                os.kill(proc.pid, signal.SIGINT)
            except ProcessLookupError:
                pass


def stop_children(procs: Iterable[subprocess.Popen[bytes]], timeout: float = 10.0) -> None:
    """SIGINT every child still running, wait up to ``timeout`` for all, then SIGKILL the ones left."""
    procs = list(procs)
    interrupt_children(procs)
    deadline = time.monotonic() + timeout
    for proc in procs:
        try:
            proc.wait(max(0.1, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
