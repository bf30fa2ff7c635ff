"""``ros2 run ebts_ga table``: check, show and explain behavior table files.

    table check FILE [--task TASK]     validate a table file (exit 1 if bad)
    table show FILE [--format F]       print it as markdown (default), csv or json
    table rules FILE                   print each actuator field's minimised rule

A bad file gives one line on stderr (``table: error: FILE: problem``) and exit
status 1, never a traceback.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence

from ..cli import HelpFormatter, fail
from ..core import TableFileError, get_task, load_table, readable_rules
from ..core.table_io import to_csv, to_markdown


def build_parser() -> argparse.ArgumentParser:
    """Argument parser of the table tool."""
    parser = argparse.ArgumentParser(
        formatter_class=HelpFormatter, prog='table', description='Check, show and explain EBTS behavior table files.'
    )
    verbs = parser.add_subparsers(dest='verb', required=True, metavar='VERB')
    check = verbs.add_parser('check', formatter_class=HelpFormatter, help='validate a table file')
    check.add_argument('file')
    check.add_argument('--task', help='also require the table to fit this task (collective, hand; default: any)')
    show = verbs.add_parser('show', formatter_class=HelpFormatter, help='print a table')
    show.add_argument('file')
    show.add_argument('--format', choices=('markdown', 'csv', 'json'), default='markdown', help='output format')
    rules = verbs.add_parser(
        'rules', formatter_class=HelpFormatter, help="print each actuator field's minimised Boolean rule"
    )
    rules.add_argument('file')
    return parser


def run(args: argparse.Namespace) -> int:
    """Carry out one verb; TableFileError and ValueError propagate to ``main``."""
    expect = get_task(args.task).spec if getattr(args, 'task', None) else None
    record = load_table(args.file, expect)
    if args.verb == 'check':
        spec = record.spec
        print(f'{args.file}: ok ({spec.task}, {spec.n} sensor bits, {spec.m} actuator bits, fitness {record.fitness})')
    elif args.verb == 'show':
        if args.format == 'csv':
            sys.stdout.write(to_csv(record))
        elif args.format == 'json':
            print(json.dumps(record.to_dict(), indent=2))
        else:
            sys.stdout.write(to_markdown(record, readable_rules(record.table, record.row_usage)))
    else:
        for field_name, by_value in readable_rules(record.table, record.row_usage).items():
            for value, expr in by_value.items():
                print(f'{field_name} = {value} when {expr}')
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``ros2 run ebts_ga table``."""
    args = build_parser().parse_args(argv)
    try:
        return run(args)
    except (TableFileError, ValueError) as exc:
        return fail('table', exc, 1)


if __name__ == '__main__':
    sys.exit(main())
