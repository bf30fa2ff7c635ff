"""``ros2 run ebts_ga experiment DIR``: run (or continue) a campaign of conditions x seeds over shared workers.

A new campaign::

    ros2 run ebts_ga experiment campaigns/paper --conditions collective:2 collective:4 hand:2 hand:4 --seeds 1-5

Continue a stopped one (the plan is read from ``DIR/campaign.json``)::

    ros2 run ebts_ga experiment campaigns/paper

A separate command, not coordinator parameters: a run stays one coordinator
process with one bag, as every other tool expects, and the campaign only
starts, watches and continues such runs.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import threading
from collections.abc import Sequence
from pathlib import Path

from ..campaign.plan import Campaign, CampaignError, plan_from_arguments
from ..campaign.runner import CampaignRunner
from ..child_processes import ExecutableNotFoundError
from ..cli import HelpFormatter, fail, positive_int
from ..run.directory_lock import DirectoryInUseError
from ..run.local_workers import LocalWorkerError

PROG = 'experiment'


def parser() -> argparse.ArgumentParser:
    """The command line of ``experiment``."""
    p = argparse.ArgumentParser(
        formatter_class=HelpFormatter,
        prog=PROG,
        description='Run every condition (task:agents) with every seed over one pool of local workers, '
        'into DIR/runs/<task>-<agents>a-s<seed>; run it again to continue a stopped campaign.',
    )
    p.add_argument('directory', type=Path, help='campaign directory (new, or one to continue)')
    p.add_argument(
        '--conditions',
        nargs='+',
        metavar='TASK:AGENTS',
        help='e.g. collective:2 hand:4 (new campaign; default: the campaign\'s)',
    )
    p.add_argument('--seeds', help='e.g. 1-5 or 1,3,7 (new campaign; default: the campaign\'s)')
    p.add_argument('--generations', type=int, default=0, help="per run; 0 = each task's paper value (default)")
    p.add_argument(
        '--set',
        action='append',
        default=[],
        metavar='KEY=VALUE',
        help='a coordinator parameter every run shares, e.g. --set population=20 '
        '(repeatable; new campaign; default: none)',
    )
    p.add_argument(
        '--variant',
        action='append',
        default=[],
        metavar='NAME=JSON',
        help='task parameters for conditions written task:agents@NAME, e.g. --variant '
        'diagonal=\'{"start_spots": [1, 4]}\' (repeatable; new campaign; default: none)',
    )
    p.add_argument('--workers', type=int, default=-1, help='local workers: -1 = one per core (default)')
    p.add_argument('--parallel', type=positive_int, default=1, help='runs at once over the workers (default 1)')
    p.add_argument('--no-progress', action='store_true', help='no progress bar')
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; 0 when every run finished, 4 when some did not, 130 when stopped, 1-2 on bad input."""
    args = parser().parse_args(argv)
    new = args.conditions is not None or args.seeds is not None
    try:
        if new and (args.conditions is None or args.seeds is None):
            raise CampaignError('a new campaign needs both --conditions and --seeds')
        if not new and (args.set or args.generations or args.variant):
            raise CampaignError(
                '--set, --variant and --generations plan a new campaign: give --conditions and --seeds too'
            )
        plan = (args.conditions, args.seeds, args.generations, args.set, args.variant)
        spec = plan_from_arguments(*plan) if new else None
        campaign = Campaign.open(args.directory, spec)
    except (CampaignError, OSError) as exc:
        return fail(PROG, exc, 2)
    workers = (os.cpu_count() or 1) if args.workers < 0 else args.workers
    if workers < 1:
        return fail(PROG, f'--workers must be >= 1 or -1, got {args.workers}', 2)
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    try:
        return CampaignRunner(campaign, workers, args.parallel, stop, progress=not args.no_progress).run()
    except DirectoryInUseError as exc:  # another runner is at it: nothing was touched
        return fail(PROG, exc, 2)
    except (CampaignError, ExecutableNotFoundError, LocalWorkerError, OSError) as exc:
        return fail(PROG, exc, 1)


if __name__ == '__main__':
    sys.exit(main())
