"""``ros2 run ebts_sim replay RUN [--best | --generation G --index I] [--episode E ...] [--output-dir D]``.

Re-simulates one recorded individual of a run (a run directory, or any bag
of it: filtered, recovered, a single .mcap), checks that its fitness,
per-episode results and row usage equal the recorded ones bit for bit, and
writes ``g<G>_i<I>_episode<E>.png`` (a strip of frames), ``.gif`` (unless
``--no-gif``) and the world bag ``g<G>_i<I>_world/`` (clock, sensors,
odometry, markers, commands, traces, episode results) for Foxglove (unless
``--no-world``). The episodes drawn default to the
individual's best one. Exit status: 0 identical; 4 the replay differs (the
first difference is printed); 1 the run or individual cannot be replayed;
2 bad arguments.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from ebts_ga.cli import HelpFormatter, fail
from ebts_ga.write_errors import describe_os_error

from ..replay import ReplayError, replay

PROG = 'replay'
DIFFERENT = 4


def build_parser() -> argparse.ArgumentParser:
    """Argument parser of the replay tool."""
    parser = argparse.ArgumentParser(
        formatter_class=HelpFormatter, prog=PROG, description='Re-simulate a recorded individual and check it.'
    )
    parser.add_argument('run', help='run directory (or a bag of a run)')
    chosen = parser.add_mutually_exclusive_group()
    chosen.add_argument('--best', action='store_true', help='the best recorded individual (default)')
    chosen.add_argument(
        '--generation', type=int, metavar='G', help='generation of the individual (with --index; default: the best)'
    )
    parser.add_argument('--index', type=int, metavar='I', help='its index in that generation (default: the best)')
    parser.add_argument(
        '--episode', type=int, action='append', metavar='E', help='episode to draw (repeatable; default: every episode)'
    )
    parser.add_argument('--output-dir', default='.', help='where the pictures and the world bag go')
    parser.add_argument('--no-gif', dest='gifs', action='store_false', help='draw the strips only')
    parser.add_argument('--no-world', dest='world', action='store_false', help='record no world bag')
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``ros2 run ebts_sim replay``."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if (args.generation is None) != (args.index is None):
        parser.error('--generation and --index go together')
    try:
        result = replay(
            args.run, args.generation, args.index, args.episode, args.output_dir, gifs=args.gifs, world=args.world
        )
    except (ReplayError, ValueError) as exc:
        return fail(PROG, exc, 1)
    except OSError as exc:
        return fail(PROG, describe_os_error(exc), 1)
    chosen = result.individual
    name = f'generation {chosen["generation"]} individual {chosen["index"]}'
    for path in result.written:
        print(path)
    if result.difference:
        return fail(PROG, f'{name} differs from its record: {result.difference}', DIFFERENT)
    print(f'{name}: fitness {result.fitness!r}, episodes and row usage identical to the record')
    return 0


if __name__ == '__main__':
    sys.exit(main())
