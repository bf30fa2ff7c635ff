"""Writing a file so that a reader (or a run resumed after kill -9) never sees half of it."""

from __future__ import annotations

import os
from pathlib import Path


def write_atomic(path: str | os.PathLike[str], text: str, *, durable: bool) -> Path:
    """Write ``text`` to ``path`` through a temporary file and a rename.

    ``durable=True`` also fsyncs the data before the rename, so the file
    survives a power cut as well as a killed process; use it for what a run
    cannot be resumed without (checkpoints, table files). Files that are
    rewritten often and can be rebuilt pass ``durable=False``.
    """
    target = Path(path)
    tmp = target.with_name(target.name + '.tmp')
    try:
        with open(tmp, 'w') as f:
            f.write(text)
            if durable:
                f.flush()
                os.fsync(f.fileno())
        os.replace(tmp, target)
    except OSError as exc:  # a full disk, say: the old file stays, the half-written one goes, the error names the file
        tmp.unlink(missing_ok=True)
        raise OSError(exc.errno, exc.strerror, str(target)) from exc
    return target
