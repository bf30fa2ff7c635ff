"""What every EBTS command line shares: the one-line error, argument types, progress bars.

A command that cannot do what it was asked prints exactly one line,
``<prog>: error: <what is wrong>``, on stderr and exits with a non-zero
status; never a traceback.
"""

from __future__ import annotations

import argparse
import sys
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from tqdm import tqdm


class HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """``--help`` with each option's default after its help, unless the help says it or the option is a flag."""

    def _get_help_string(self, action: argparse.Action) -> str | None:
        text = action.help or ''
        if 'default' in text or action.default in (None, argparse.SUPPRESS) or action.nargs == 0:
            return text
        return f'{text} (default: %(default)s)'


def progress_bar(
    total: int | None, desc: str, unit: str, *, shown: bool = True, initial: int = 0, terminal_only: bool = False
) -> tqdm:
    """A progress bar on stderr: the one policy of every EBTS command.

    Shown unless the user turned it off (``shown``: ``--no-progress``,
    ``progress:=false``). A long job (an evolution, a deployment) shows it
    in a log too; a tool whose output is data (the bag verbs) or one that
    prints plain progress lines instead (a campaign) asks for it on a
    terminal only, where it disappears when done.
    """
    # imported here: every node and tool imports this module, and tqdm's import is 35 ms of each start
    from tqdm import tqdm

    return tqdm(
        total=total,
        initial=initial,
        desc=desc,
        unit=unit,
        file=sys.stderr,
        disable=(None if terminal_only else False) if shown else True,
        leave=not terminal_only,
        dynamic_ncols=True,
    )


def fail(prog: str, message: object, status: int) -> int:
    """Print ``prog: error: message`` on one line of stderr and return ``status``."""
    text = ' '.join(str(message).split())  # one line, whatever the message held
    print(f'{prog}: error: {text}', file=sys.stderr)
    return status


def positive_int(text: str) -> int:
    """Argparse type: an integer >= 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'{text!r} is not an integer') from None
    if value < 1:
        raise argparse.ArgumentTypeError(f'{value} is not >= 1')
    return value


def probability(text: str) -> float:
    """Argparse type: a probability in [0, 1]."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'{text!r} is not a number') from None
    if not 0.0 <= value <= 1.0:
        raise argparse.ArgumentTypeError(f'{value} is not in [0, 1]')
    return value
