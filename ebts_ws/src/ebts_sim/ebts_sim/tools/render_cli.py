"""``ros2 run ebts_sim render``: pictures of a behavior table at work.

    render TABLE.json [--agents N] [--episode E] [--output-dir DIR]
    render --task collective --genome 0101... [--agents N] ...

Writes ``<name>_episode<E>.png`` (a strip of frames like the paper's Fig. 11)
and ``<name>_episode<E>.gif`` (the whole episode) into the output directory
and prints their paths.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from ebts_ga.cli import HelpFormatter, fail, positive_int
from ebts_ga.core import TableFileError, genome_from_string, get_task, load_table

from ..evaluators import make_evaluator
from ..render import render_gif, render_strip


def build_parser() -> argparse.ArgumentParser:
    """Argument parser of the render tool."""
    parser = argparse.ArgumentParser(
        formatter_class=HelpFormatter, prog='render', description='Render an evaluation of a behavior table.'
    )
    parser.add_argument('table', nargs='?', help='table JSON file (or use --genome with --task)')
    parser.add_argument('--genome', help="the genome as a string of '0'/'1' (instead of a table file; default: none)")
    parser.add_argument('--task', help='task of --genome (collective, hand; default: none)')
    parser.add_argument('--agents', type=positive_int, default=2, help='robots or fingertips')
    parser.add_argument('--episode', type=int, action='append', help='episode to render (repeatable; default 0)')
    parser.add_argument('--output-dir', default='.', help='where the PNG and GIF go')
    return parser


def run(args: argparse.Namespace) -> list[Path]:
    """Render and return the written paths; ValueError/TableFileError on bad input."""
    if (args.table is None) == (args.genome is None):
        raise ValueError('give a table file or --genome (with --task), not both or neither')
    if args.table:
        record = load_table(args.table)
        task, genome, name = record.spec.task, record.table.genome, Path(args.table).stem
        # the model the table was evolved under (a file without readings: their first values)
        readings = get_task(task).params_type.readings_from_record(record.readings)
    else:
        if not args.task:
            raise ValueError('--genome needs --task')
        spec = get_task(args.task).spec
        try:
            genome = genome_from_string(args.genome.strip(), spec.genome_length)
        except ValueError as exc:
            raise ValueError(f'--genome must be {spec.genome_length} characters of 0 and 1: {exc}') from None
        task, name, readings = args.task, 'genome', {}
    evaluator = make_evaluator(task, args.agents, readings)
    episodes = args.episode or [0]
    result = evaluator.evaluate([genome], episodes=episodes, record=True)
    draw, view = evaluator.picture()
    out = Path(args.output_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for trace, outcome in zip(result.traces, result.evaluations[0].episodes, strict=True):
        title = (
            f'{task}, {args.agents} agents, episode {trace.episode}: E1 {outcome.e1:.1f}, '
            f'E2 {outcome.e2:.1f}, final distance {outcome.final_distance:.0f} px'
        )
        stem = out / f'{name}_episode{trace.episode}'
        written.append(render_strip(trace, draw, view, stem.with_suffix('.png'), title=title))
        written.append(render_gif(trace, draw, view, stem.with_suffix('.gif')))
    return written


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``ros2 run ebts_sim render``."""
    args = build_parser().parse_args(argv)
    try:
        for path in run(args):
            print(path)
    except (TableFileError, ValueError, OSError) as exc:  # OSError: e.g. an output directory it cannot make
        return fail('render', exc, 1)
    return 0


if __name__ == '__main__':
    sys.exit(main())
