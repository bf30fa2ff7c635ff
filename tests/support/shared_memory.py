"""Fast DDS shared-memory files of processes that are gone (a kill -9 leaves them), found and removed.

Two kinds stay behind:

* a participant's segment or listening port with its lock file (``_el``/``_sl``)
  that no live process holds: ``fastdds shm clean`` finds and removes these;
* a port segment (``fastrtps_portN``, with its ``sem.fastrtps_portN_mutex``)
  whose lock file is already gone: its listener closed cleanly, but a killed
  sender still counted as one of its users, so the segment was never freed.
  ``fastdds shm clean`` looks at lock files only and never sees these; they
  are dead when no live process has them mapped.
"""

from __future__ import annotations

import fcntl
import os
import re
import subprocess
import time
from pathlib import Path

SHM_DIR = Path('/dev/shm')
LOCK_FILE = re.compile(r'^fastrtps_(port\d{1,5}|[0-9a-z]{16})_(el|sl)$')  # what `fastdds shm clean` looks at
PORT_FILE = re.compile(r'^(?:sem\.)?fastrtps_port(\d{1,5})(?:_mutex)?$')  # a port segment or its named mutex
SETTLE_S = 2.0  # younger files may belong to a participant that is still opening its port


def zombie_shared_memory() -> list[str]:
    """Fast DDS files that no live process holds: unlocked lock files and orphaned port segments."""
    return sorted(_unlocked_lock_files() + orphaned_port_files())


def _unlocked_lock_files() -> list[str]:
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


def orphaned_port_files() -> list[str]:
    """Port segments and port mutexes without a lock file that no live process maps (a killed user left them)."""
    mapped = _mapped_shared_memory()
    now = time.time()
    found = []
    for path in SHM_DIR.iterdir():
        match = PORT_FILE.match(path.name)
        if match is None or path.name in mapped:
            continue
        port = match.group(1)
        if any((SHM_DIR / f'fastrtps_port{port}_{kind}').exists() for kind in ('el', 'sl')):
            continue  # its listener's lock decides (the first kind)
        try:
            if now - path.stat().st_ctime < SETTLE_S:
                continue
        except FileNotFoundError:
            continue
        found.append(path.name)
    return found


def _mapped_shared_memory() -> set[str]:
    """Names of the /dev/shm files that some live process has mapped."""
    names: set[str] = set()
    for maps in Path('/proc').glob('[0-9]*/maps'):
        try:
            text = maps.read_text()
        except OSError:
            continue  # gone meanwhile, or not ours to read
        for line in text.splitlines():
            at = line.find('/dev/shm/')
            if at >= 0:
                names.add(line[at + len('/dev/shm/') :].removesuffix(' (deleted)'))
    return names


def clean_shared_memory() -> None:
    """Remove the files of dead owners: Fast DDS's own tool, then the orphaned ports it does not see."""
    subprocess.run(['fastdds', 'shm', 'clean'], capture_output=True, timeout=30, check=False)
    for name in orphaned_port_files():
        try:
            os.unlink(SHM_DIR / name)
        except FileNotFoundError:
            pass
