"""What a command that refuses bad input must have printed: exactly one ``<prog>: error:`` line, no traceback."""

from __future__ import annotations

import subprocess


def one_error_line(prog: str, result: subprocess.CompletedProcess[str]) -> str:
    """The single ``prog: error:`` line of ``result``'s stderr (asserting there is one and no traceback)."""
    assert 'Traceback' not in result.stderr, result.stderr
    errors = [line for line in result.stderr.splitlines() if line.startswith(f'{prog}: error:')]
    assert len(errors) == 1, result.stderr
    return errors[0]
