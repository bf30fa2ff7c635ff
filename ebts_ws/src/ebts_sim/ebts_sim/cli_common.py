"""Bits the EBTS command-line tools share: argument types and the one-line error exit."""
from __future__ import annotations

import argparse
import sys


def positive_int(text: str) -> int:
    """argparse type: an integer >= 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'{text!r} is not an integer') from None
    if value < 1:
        raise argparse.ArgumentTypeError(f'{value} is not >= 1')
    return value


def rate(text: str) -> float:
    """argparse type: a probability in [0, 1]."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'{text!r} is not a number') from None
    if not 0.0 <= value <= 1.0:
        raise argparse.ArgumentTypeError(f'{value} is not in [0, 1]')
    return value


def fail(prog: str, message: object) -> int:
    """Print ``prog: error: message`` on one line and return exit status 1."""
    print(f'{prog}: error: {message}', file=sys.stderr)
    return 1
