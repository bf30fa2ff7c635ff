"""Run keys: the shared secret that signs a run's traffic (no ROS here).

A key file holds 32 random bytes as 64 hex digits on one line, made by
``ros2 run ebts_ga keygen``. Every node of a run is given the same file by
its ``auth_key_file`` parameter or, when that is empty, by the
``EBTS_AUTH_KEY_FILE`` environment variable; with neither, nothing is signed
or checked (the behaviour of a single trusted host).
"""

from __future__ import annotations

import hashlib
import os
import secrets
import stat
from pathlib import Path

KEY_BYTES = 32
ENV_VAR = 'EBTS_AUTH_KEY_FILE'


class RunKeyError(ValueError):
    """A key file that cannot be used; the message says why in one line."""


def key_path(parameter: str) -> str:
    """The key file to use, as an absolute path: the parameter if set, else ``$EBTS_AUTH_KEY_FILE``, else '' (none)."""
    path = parameter or os.environ.get(ENV_VAR, '')
    return os.path.abspath(os.path.expanduser(path)) if path else ''


def load_key(path: str) -> bytes | None:
    """The key in ``path`` (None for ''); RunKeyError for a missing, unreadable or malformed file."""
    if not path:
        return None
    try:
        text = Path(path).read_text(encoding='ascii').strip()
    except (OSError, UnicodeDecodeError) as exc:
        raise RunKeyError(f'cannot read key file {path}: {getattr(exc, "strerror", None) or exc}') from None
    try:
        key = bytes.fromhex(text)
    except ValueError:
        key = b''
    if len(key) != KEY_BYTES:
        raise RunKeyError(
            f'key file {path} must hold {2 * KEY_BYTES} hex digits (make one with `ros2 run ebts_ga keygen`)'
        )
    return key


def key_id(key: bytes) -> str:
    """A short public name of a key (a hash prefix; it reveals nothing of the key), for logs and records."""
    return hashlib.sha256(b'ebts key id\0' + key).hexdigest()[:12]


def write_new_key(path: Path, *, force: bool = False) -> bytes:
    """Write a fresh random key to ``path``, readable by its owner only; refuses to overwrite unless ``force``."""
    key = secrets.token_bytes(KEY_BYTES)
    try:
        path.parent.mkdir(mode=0o700, parents=True, exist_ok=True)
    except OSError as exc:
        raise RunKeyError(f'cannot create {path.parent}: {exc.strerror}') from None
    flags = os.O_WRONLY | os.O_CREAT | (os.O_TRUNC if force else os.O_EXCL)
    try:
        fd = os.open(path, flags, stat.S_IRUSR | stat.S_IWUSR)
    except FileExistsError:
        raise RunKeyError(
            f'{path} exists; pass --force to replace it (every node of a run needs the same key)'
        ) from None
    except OSError as exc:
        raise RunKeyError(f'cannot write {path}: {exc.strerror}') from None
    with os.fdopen(fd, 'w', encoding='ascii') as f:
        os.fchmod(f.fileno(), stat.S_IRUSR | stat.S_IWUSR)  # also when --force replaced a laxer file
        f.write(key.hex() + '\n')
    return key
