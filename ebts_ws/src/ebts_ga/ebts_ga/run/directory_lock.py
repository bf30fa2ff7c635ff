"""One owner per run or campaign directory: an exclusive ``flock`` held for as long as the owner lives.

The lock is on ``<directory>/.ebts.lock``. The kernel drops it when the
process ends, however it ends (a kill -9 leaves no stale lock), so a resume
after a crash starts at once, while a second coordinator or campaign runner
on a live directory is refused before it touches anything. The file says
who holds it (pid, host, what, since when) for the refusal's message; its
contents are never trusted for the lock itself.

The descriptor is not inherited (Python's default): a local worker that
outlives its coordinator does not keep the directory locked.
"""

from __future__ import annotations

import fcntl
import json
import os
import socket
import time
from pathlib import Path

LOCK_FILE = '.ebts.lock'


class DirectoryInUseError(RuntimeError):
    """Another live process owns the directory; the message names it."""


class DirectoryLock:
    """An exclusive lock on a directory, held until :meth:`release` or the end of the process."""

    def __init__(self, directory: Path, fd: int):
        self.directory = directory
        self._fd: int | None = fd

    @classmethod
    def acquire(cls, directory: str | os.PathLike[str], owner: str) -> DirectoryLock:
        """Lock ``directory`` (which must exist) for ``owner`` (e.g. 'coordinator'), or raise DirectoryInUseError.

        OSError if the lock file cannot be made (a read-only directory, say).
        """
        directory = Path(directory)
        fd = os.open(directory / LOCK_FILE, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = _holder(fd)
            os.close(fd)
            raise DirectoryInUseError(f'{directory} is in use by {holder}; wait for it to end, or stop it') from None
        except BaseException:
            os.close(fd)
            raise
        lock = cls(directory, fd)
        try:
            lock._describe(owner)
        except OSError:
            pass  # a full disk: the lock holds without its description
        return lock

    def _describe(self, owner: str) -> None:
        assert self._fd is not None
        since = time.strftime('%Y-%m-%dT%H:%M:%S%z')
        text = json.dumps({'owner': owner, 'pid': os.getpid(), 'host': socket.gethostname(), 'since': since})
        os.ftruncate(self._fd, 0)
        os.pwrite(self._fd, (text + '\n').encode(), 0)

    @property
    def held(self) -> bool:
        """Whether this object still holds the lock."""
        return self._fd is not None

    def release(self) -> None:
        """Give the directory up (the lock file stays: removing it would race with a new owner's flock)."""
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None


def _holder(fd: int) -> str:
    """'coordinator pid 123 on host (since ...)', from what the owner wrote, or 'another process'."""
    try:
        info = json.loads(os.pread(fd, 4096, 0).decode())
        return f'{info["owner"]} pid {int(info["pid"])} on {info["host"]} (since {info["since"]})'
    except (OSError, ValueError, KeyError, TypeError):
        return 'another process'  # it has not written its description yet
