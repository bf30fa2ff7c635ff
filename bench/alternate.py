#!/usr/bin/env python3
"""Run one benchmark command against two builds in turn, round by round: a baseline's and this checkout's.

Each round runs the command once with the baseline's workspace sourced
(``--baseline DIR``: a clone of, say, the commit you start from, built with
its scripts/setup.sh), then once with this checkout's. The command itself
runs in this checkout (its bench scripts), so only the installed packages
differ. Every round is printed; the last line gives both medians and their
ratio (this checkout / baseline) of the number ``--key`` names in the
command's last line (one JSON object; ``a.b`` for a nested key); a copy goes to
bench/results/alternate_<key>.json.

Usage: bench/alternate.py --baseline DIR [--rounds 3] --key KEY -- COMMAND...
e.g.   bench/alternate.py --baseline /tmp/base --key paper_run_s --
           python bench/paper_run.py --task collective --skipping on
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
from pathlib import Path

from bench_results import write_result
from ebts_ga.child_processes import run_child

HERE = Path(__file__).resolve().parents[1]


def measured(workspace: Path, command: list[str], key: str) -> float:
    """Run ``command`` with ``workspace``'s install sourced; the value of ``key`` in its last output line."""
    setup = workspace / 'ebts_ws' / 'install' / 'setup.bash'
    if not setup.is_file():
        raise SystemExit(f'alternate: no build at {setup} (run scripts/setup.sh there)')
    argv = ['bash', '-c', f'source {setup} && exec "$@"', 'alternate', *command]
    done = run_child(argv, env=dict(os.environ))
    if done.returncode != 0:
        raise SystemExit(f'alternate: {" ".join(command)} failed under {workspace}:\n{done.stderr[-3000:]}')
    value = json.loads(done.stdout.strip().splitlines()[-1])
    for part in key.split('.'):
        value = value[part]
    return float(value)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--baseline', type=Path, required=True, help='a checkout built with scripts/setup.sh')
    parser.add_argument('--rounds', type=int, default=3)
    parser.add_argument('--key', required=True, help='the number to compare, from the last output line')
    parser.add_argument('command', nargs=argparse.REMAINDER, help='-- then the benchmark command')
    args = parser.parse_args()
    command = args.command[1:] if args.command[:1] == ['--'] else args.command
    if not command:
        parser.error('no command given after --')
    baseline, current = [], []
    for round_ in range(1, args.rounds + 1):
        baseline.append(measured(args.baseline.resolve(), command, args.key))
        current.append(measured(HERE, command, args.key))
        print(f'round {round_}: baseline {baseline[-1]:.4g}, this checkout {current[-1]:.4g}', flush=True)
    b, c = statistics.median(baseline), statistics.median(current)
    write_result(
        f'alternate_{args.key}',
        {
            'command': ' '.join(command),
            'baseline': str(args.baseline),
            'baseline_rounds': baseline,
            'rounds': current,
            'baseline_median': b,
            'median': c,
            'ratio': round(c / b, 4),
        },
    )


if __name__ == '__main__':
    main()
