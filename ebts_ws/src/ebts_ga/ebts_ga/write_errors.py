"""Errors of the storage under a run: a full disk, a failing one, a read-only one, a spent quota.

Such an error is no bug and no bad input: it ends what was writing with one
line naming the file (``cannot write <file>: No space left on device``), and
what was written before stays readable. A write on an open file raises an
OSError without a file name; :func:`naming` puts the file's name in.
"""

from __future__ import annotations

import errno
import os
from collections.abc import Iterator
from contextlib import contextmanager

STORAGE_ERRNOS = frozenset({errno.ENOSPC, errno.EIO, errno.EROFS, errno.EDQUOT})


def is_storage_error(exc: BaseException) -> bool:
    """Whether ``exc`` says the storage cannot take a write (not that the program did something wrong)."""
    return isinstance(exc, OSError) and exc.errno in STORAGE_ERRNOS


def storage_message(exc: OSError) -> str:
    """'cannot write <file>: <what the system says>'."""
    where = exc.filename if exc.filename is not None else 'a file'
    return f'cannot write {os.fsdecode(where)}: {exc.strerror}'


@contextmanager
def naming(path: str | os.PathLike[str]) -> Iterator[None]:
    """Give an OSError raised inside (by a write on an open file, say) the name of ``path``."""
    try:
        yield
    except OSError as exc:
        if exc.filename is None:
            raise OSError(exc.errno, exc.strerror, os.fspath(path)) from exc
        raise


def describe_os_error(exc: OSError) -> str:
    """One line for a tool's error: 'cannot write <file>: ...' for the storage, else '<file>: <what went wrong>'."""
    if is_storage_error(exc):
        return storage_message(exc)
    where = '' if exc.filename is None else f'{os.fsdecode(exc.filename)}: '
    return f'{where}{exc.strerror or exc}'
