"""``ros2 run ebts_ga bag VERB PATH ...``: inspect, check, export, cut and play a bag.

PATH is a run directory, a deployment bag, any rosbag2 directory or one
.mcap file, complete or cut by kill -9. Verbs::

    info PATH [-s mcap] [-t] [-v] [--json]
    check PATH [--recover OUT]
    export PATH --topic T [--format csv|ndjson] [--start S] [--end E] [-o FILE]
    filter PATH OUT [--topics T ...] [--exclude-topics T ...] [--start S] [--end E] [--generations A:B]
    convert -i PATH [mcap] -o OUTPUT_OPTIONS.yaml
    reindex DIRECTORY [-s mcap]
    play PATH [--rate R] [--topics T ...] [-e RE] [-x RE] [--exclude-topics T ...] [--loop] [--start-offset S]
         [--playback-duration S] [--playback-until-sec T] [--clock [HZ]] [--clock-topics T ...] [-m OLD:=NEW ...]
         [--qos-profile-overrides-path FILE] [-p] [--disable-keyboard-controls] [--delay S] [--verify-agent]

Times (--start, --end) are seconds from the bag's first message, ISO 8601
instants or @nanoseconds. Exit status: 0 done; 1 nothing usable or bad
input (one line on stderr); 2 bad arguments; 3 ``check`` found problems but
messages are readable (``--recover`` keeps them); 4 ``play --verify-agent``
found an agent that acts otherwise than recorded. Only ``play`` needs rclpy;
no verb but ``reindex`` writes to its input, and ``reindex`` writes only its
metadata.yaml.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ..cli import HelpFormatter, fail, progress_bar
from ..recording.bag_files import Bag, BagError, open_bag
from ..write_errors import describe_os_error, naming
from .check import check_bag, recoverable
from .convert import read_output_options
from .export import FORMATS, export
from .info import render, summarize
from .selection import Selection

# The verbs that write a bag (filter, convert, reindex, check --recover) import the writer when they run: it
# brings the core and numpy, about 0.19 s of every start of the verbs that only read (info, check, export).

PROG = 'bag'


def _progress(what: str, total: int | None = None) -> Any:
    """A progress bar on stderr, shown only on a terminal."""
    return progress_bar(total, what, 'msg', terminal_only=True)


def _open(path: str) -> Bag:
    bar = _progress('scanning', None)
    bar.unit = 'file'

    def scanned(done: int, total: int) -> None:
        bar.total = total
        bar.update(1)

    bag = open_bag(path, progress=scanned)
    scans = bag.scans
    bar.close()
    if not any(s.is_mcap for s in scans):
        first = scans[0].defects[0] if scans[0].defects else 'not readable'
        raise BagError(f'nothing usable in {path}: {bag.files[0].name}: {first}')
    return bag


def _info(args: argparse.Namespace) -> int:
    if args.topic_name and args.verbose:  # as ros2 bag info warns
        print("Warning! You have set both the '-t' and '-v' parameters. The '-t' parameter will be ignored.")
    summary = summarize(_open(args.path))
    if args.json:
        print(json.dumps(summary, indent=1))
    elif args.topic_name and not args.verbose:
        print('\n'.join(t['name'] for t in summary['topics']))
    else:  # -v would add services' requests and responses: an EBTS bag records none
        print(render(summary))
    return 0


def _storage(text: str) -> str:
    """Argparse type of -s/--storage: EBTS reads MCAP storage only."""
    if text != 'mcap':
        raise argparse.ArgumentTypeError(f"storage {text!r} is not supported: EBTS reads MCAP bags only (-s mcap)")
    return text


def _check(args: argparse.Namespace) -> int:
    bag = _open(args.path)
    total = sum(len(s.messages) for s in bag.scans)
    with _progress('decoding', total) as bar:
        report = check_bag(bag, bar)
    for problem in report.problems:
        print(f'problem: {problem}')
    print(
        f'{len(report.problems)} problems; {report.messages} messages readable in {report.files} files, '
        f'{report.undecodable} of them do not decode'
    )
    if args.recover:
        from .rewrite import write_selection

        written = write_selection(bag, args.recover, recoverable(bag, report))
        print(f'recovered {written} messages into {args.recover}')
    return report.status


def _selection(args: argparse.Namespace) -> Selection:
    return Selection(
        tuple(getattr(args, 'topics', None) or ()),
        tuple(getattr(args, 'exclude_topics', None) or ()),
        args.start,
        args.end,
        getattr(args, 'generations', None),
    )


def _export(args: argparse.Namespace) -> int:
    bag = _open(args.path)
    if args.output and Path(args.output).resolve() in {p.resolve() for p in bag.files}:
        raise BagError(f'{args.output} is a file of the bag; export never writes over its input')
    chosen = Selection((args.topic,), (), args.start, args.end).messages(bag)
    if args.output:
        with naming(args.output), open(args.output, 'w', newline='') as out:
            count = export(chosen, args.format, out, bag.start_ns)
        print(f'{count} rows of {args.topic} written to {args.output}', file=sys.stderr)
    else:
        export(chosen, args.format, sys.stdout, bag.start_ns)
    return 0


def _filter(args: argparse.Namespace) -> int:
    from .rewrite import write_selection

    bag = _open(args.path)
    count = write_selection(bag, args.output, _selection(args).messages(bag))
    print(f'{count} messages written to {args.output}')
    return 0


def _convert(args: argparse.Namespace) -> int:
    from .rewrite import check_output, write_selection

    path, *storage = args.input
    if storage not in ([], ['mcap']):
        raise BagError(f"storage {' '.join(storage)!r} is not supported: EBTS reads MCAP bags only (-i {path} mcap)")
    outputs = read_output_options(Path(args.output_options))
    bag = _open(path)
    for output in outputs:  # every output is checked before the first is written
        check_output(bag, output.uri)
        output.selection.check(bag)
    for output in outputs:
        count = write_selection(bag, output.uri, output.selection.messages(bag))
        print(f'{count} messages written to {output.uri}')
    return 0


def _reindex(args: argparse.Namespace) -> int:
    from .reindex import reindex

    done = reindex(Path(args.path))
    for name in done.skipped:
        print(f'skipped {name}: not an MCAP file')
    for damage in done.damaged:
        print(f'read in part: {damage}')
    print(f'{args.path}/metadata.yaml rebuilt: {done.files} files, {done.messages} messages, {done.topics} topics')
    return 0


def _play(args: argparse.Namespace) -> int:
    from .play import play_main  # the one verb that needs rclpy

    return play_main(args, _open(args.path))


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``bag`` and its verbs."""
    parser = argparse.ArgumentParser(
        formatter_class=HelpFormatter,
        prog=PROG,
        description=(
            'Inspect, check, export, filter, convert, reindex and play bags: '
            'run directories, deployment bags, .mcap files.'
        ),
    )
    verbs = parser.add_subparsers(dest='verb', metavar='VERB', required=True)

    info = verbs.add_parser(
        'info', formatter_class=HelpFormatter, help='files, times and topics, and the run or deployment the bag records'
    )
    info.add_argument('path')
    info.add_argument('-s', '--storage', type=_storage, default='mcap', help='storage id of the bag (mcap only)')
    info.add_argument('-t', '--topic-name', action='store_true', help='only display topic names')
    info.add_argument(
        '-v', '--verbose', action='store_true', help="also services' requests and responses (an EBTS bag has none)"
    )
    info.add_argument('--json', action='store_true', help='print the summary as JSON')
    info.set_defaults(func=_info)

    check = verbs.add_parser(
        'check',
        formatter_class=HelpFormatter,
        help='validate every file and message (exit 0 fine, 3 with loss, 1 unusable)',
    )
    check.add_argument('path')
    check.add_argument(
        '--recover', metavar='OUT', help='write everything readable as a complete bag in OUT (default: none)'
    )
    check.set_defaults(func=_check)

    export = verbs.add_parser(
        'export', formatter_class=HelpFormatter, help="one topic's messages as CSV or NDJSON rows"
    )
    export.add_argument('path')
    export.add_argument('--topic', required=True, help='the topic whose messages become rows')
    export.add_argument('--format', choices=FORMATS, default='csv', help='row format')
    export.add_argument('--start', help='first log time kept (default: the first)')
    export.add_argument('--end', help='last log time kept (default: the last)')
    export.add_argument('-o', '--output', help='file to write (default: standard output)')
    export.set_defaults(func=_export)

    cut = verbs.add_parser('filter', formatter_class=HelpFormatter, help='write a selection of the bag as a new bag')
    cut.add_argument('path')
    cut.add_argument('output', metavar='OUT', help='new bag directory')
    cut.add_argument('--topics', nargs='+', metavar='T', help='keep only these topics (default: every topic)')
    cut.add_argument('--exclude-topics', nargs='+', metavar='T', help='drop these topics (default: none)')
    cut.add_argument('--start', help='first log time kept (default: the first)')
    cut.add_argument('--end', help='last log time kept (default: the last)')
    cut.add_argument(
        '--generations', metavar='A:B', help='keep generations A to B (messages without one stay; default: all)'
    )
    cut.set_defaults(func=_filter)

    convert = verbs.add_parser(
        'convert',
        formatter_class=HelpFormatter,
        help="write bags chosen by a rosbag2 output options file (topics, a time window; mcap)",
    )
    convert.add_argument(
        '-i', '--input', nargs='+', required=True, metavar=('PATH', 'STORAGE'), help='the bag to read (storage: mcap)'
    )
    convert.add_argument(
        '-o',
        '--output-options',
        required=True,
        metavar='OUTPUT_OPTIONS.yaml',
        help='YAML with output_bags: uri, storage_id, topics, exclude_topics, all_topics, start_time_ns, end_time_ns',
    )
    convert.set_defaults(func=_convert)

    rebuild = verbs.add_parser(
        'reindex', formatter_class=HelpFormatter, help="rebuild a bag directory's metadata.yaml from its MCAP files"
    )
    rebuild.add_argument('path', metavar='DIRECTORY', help='the bag directory')
    rebuild.add_argument('-s', '--storage', type=_storage, default='mcap', help='storage id of the bag (mcap only)')
    rebuild.set_defaults(func=_reindex)

    play = verbs.add_parser(
        'play',
        formatter_class=HelpFormatter,
        help='publish the recorded messages at their recorded timing (needs rclpy)',
    )
    play.add_argument('path')
    play.add_argument('-r', '--rate', type=float, default=1.0, help='playback speed factor')
    play.add_argument('--topics', nargs='+', metavar='T', help='play only these topics (default: every topic)')
    play.add_argument(
        '-e', '--regex', metavar='RE', help='play also the topics this regular expression finds (default: none)'
    )
    play.add_argument(
        '-x', '--exclude-regex', metavar='RE', help='leave out the topics this expression finds (default: none)'
    )
    play.add_argument('--exclude-topics', nargs='+', metavar='T', help='leave out these topics (default: none)')
    play.add_argument('-l', '--loop', action='store_true', help='play again from the start when done')
    play.add_argument('--start-offset', type=float, default=0.0, metavar='S', help='skip the first S seconds')
    play.add_argument(
        '--playback-duration', type=float, metavar='S', help='play S seconds of the bag (default: to its end)'
    )
    play.add_argument(
        '--playback-until-sec', type=float, metavar='T', help='play up to bag time T [s] (default: to its end)'
    )
    play.add_argument(
        '--playback-until-nsec', type=int, metavar='T', help='play up to bag time T [ns] (default: to its end)'
    )
    play.add_argument(
        '--clock', type=float, nargs='?', const=40.0, default=None, metavar='HZ', help='publish /clock (default 40 Hz)'
    )
    play.add_argument(
        '--clock-topics',
        nargs='+',
        metavar='T',
        help='publish /clock at the time of each message of these topics (default: none)',
    )
    play.add_argument(
        '-m', '--remap', nargs='+', metavar='OLD:=NEW', help='publish topic OLD as NEW (default: no remapping)'
    )
    play.add_argument(
        '--qos-profile-overrides-path',
        metavar='FILE',
        help='YAML: topic -> history, depth, reliability, durability to publish it with (default: as recorded)',
    )
    play.add_argument(
        '--read-ahead-queue-size',
        type=int,
        default=1000,
        metavar='N',
        help='accepted for ros2 bag compatibility: the player reads the selected messages at start',
    )
    play.add_argument(
        '-p', '--start-paused', action='store_true', help='wait for ~/resume (or SPACE) before the first message'
    )
    play.add_argument(
        '--disable-keyboard-controls', action='store_true', help='ignore the keyboard (SPACE, arrows) on a terminal'
    )
    play.add_argument('-d', '--delay', type=float, default=0.0, metavar='S', help='wait S seconds before playing')
    play.add_argument(
        '--verify-agent',
        action='store_true',
        help="feed a deployment's recorded sensors to the running agents frame by frame and compare their commands",
    )
    play.add_argument(
        '--agent-timeout', type=float, default=10.0, metavar='S', help='--verify-agent: seconds to wait for an answer'
    )
    play.set_defaults(func=_play)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``ros2 run ebts_ga bag``."""
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args))
    except BagError as exc:
        return fail(PROG, exc, 1)
    except BrokenPipeError:  # the reader (e.g. head) stopped reading: not an error
        sys.stdout = open(os.devnull, 'w')  # noqa: SIM115 - so that the final flush at exit does not fail
        return 0

    except OSError as exc:  # an output it cannot write, a file that vanished
        return fail(PROG, describe_os_error(exc), 1)
    except KeyboardInterrupt:
        return 130


if __name__ == '__main__':
    sys.exit(main())
