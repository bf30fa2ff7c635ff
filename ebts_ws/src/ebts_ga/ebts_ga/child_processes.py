"""Starting child processes that die with their parent, whatever kills the parent (Linux)."""

from __future__ import annotations

import ctypes
import signal
import subprocess
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import IO, Any

PR_SET_PDEATHSIG = 1
_libc = ctypes.CDLL(None, use_errno=True)


def die_with_parent() -> None:
    """In a child between fork and exec: ask the kernel to SIGKILL it when its parent dies (even by kill -9)."""
    _libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)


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
