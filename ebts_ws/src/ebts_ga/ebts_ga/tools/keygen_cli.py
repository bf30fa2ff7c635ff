"""``ros2 run ebts_ga keygen PATH``: make a run key, the shared secret that signs a run's traffic.

Give every node of the run the same file (``-p auth_key_file:=PATH`` or
``EBTS_AUTH_KEY_FILE=PATH``). The file is created readable by its owner only;
an existing one is never replaced without ``--force``.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from ..cli import HelpFormatter, fail
from ..run.key import ENV_VAR, RunKeyError, key_id, write_new_key


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; exit 0 when written, 1 when the file cannot be written, 2 on bad arguments."""
    parser = argparse.ArgumentParser(
        formatter_class=HelpFormatter, prog='keygen', description='Write a new random EBTS run key (32 bytes, hex).'
    )
    parser.add_argument('path', type=Path, help='key file to create')
    parser.add_argument('--force', action='store_true', help='replace an existing file')
    args = parser.parse_args(argv)
    try:
        key = write_new_key(args.path, force=args.force)
    except RunKeyError as exc:
        return fail('keygen', exc, 1)
    print(
        f'wrote run key {key_id(key)} to {args.path}; give every node of the run this file '
        f'(-p auth_key_file:={args.path} or {ENV_VAR}={args.path})'
    )
    return 0


if __name__ == '__main__':
    sys.exit(main())
