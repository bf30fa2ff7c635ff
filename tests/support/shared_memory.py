"""Fast DDS shared-memory files of processes that are gone (a kill -9 leaves them), found and removed."""

from __future__ import annotations

import fcntl
import re
import subprocess
from pathlib import Path

SHM_DIR = Path('/dev/shm')
LOCK_FILE = re.compile(r'^fastrtps_(port\d{1,5}|[0-9a-z]{16})_(el|sl)$')  # what `fastdds shm clean` looks at


def zombie_shared_memory() -> list[str]:
    """Lock files of Fast DDS segments and ports that no live process holds (their owner was killed)."""
    found = []
    for path in sorted(SHM_DIR.glob('fastrtps_*')):
        if not LOCK_FILE.match(path.name):
            continue
        try:
            with open(path, 'rb') as f:
                fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)  # a live owner holds it locked
                fcntl.flock(f, fcntl.LOCK_UN)
        except BlockingIOError:
            continue
        except OSError:
            continue  # removed meanwhile
        found.append(path.name)
    return found


def clean_shared_memory() -> None:
    """Remove the files of dead owners with Fast DDS's own tool (live ones stay)."""
    subprocess.run(['fastdds', 'shm', 'clean'], capture_output=True, timeout=30, check=False)
