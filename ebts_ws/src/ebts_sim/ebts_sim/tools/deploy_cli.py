"""``ros2 run ebts_sim deploy TABLE_OR_RUN_DIR``: run a table on a live world with one agent process per robot.

    deploy runs/<run id> [--episode E ...] [--mode lockstep|realtime] [--agents N] [--output-dir DIR]

Starts ``ebts_sim world`` and one ``ebts_ga agent`` per robot or fingertip
(each in its namespace, each dying with this process), records every topic
to a bag in the output directory (default ``<run dir>/deployment``, or
``deployment`` beside a table file), shows progress, and prints for each
episode the fitness obtained beside the fitness the evaluator computes. In
lockstep it exits 0 when they are identical frame by frame (sensor bits,
poses, E1 and E2); otherwise it names the first frame, agent and bit that
differ and exits 1. Bad input: one line, exit 2.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from pathlib import Path

import rclpy

from ebts_ga.cli import HelpFormatter, fail, positive_int, progress_bar
from ebts_ga.core import TableFileError
from ebts_ga.ros.dds_profile import DdsSettingsError
from ebts_ga.ros.node_main import init_without_signal_handlers
from ebts_ga.write_errors import describe_os_error

from ..deployment import DeploymentError, best_episode, deploy, episode_gifs, fitness_line, resolve_target


def build_parser() -> argparse.ArgumentParser:
    """Argument parser of the deploy tool."""
    parser = argparse.ArgumentParser(
        formatter_class=HelpFormatter,
        prog='deploy',
        description='Deploy a behavior table to agent nodes on a live '
        'world, record it, and check it against the evaluator.',
    )
    parser.add_argument('target', help='a table JSON file, a run directory or a bag of a run')
    parser.add_argument(
        '--episode', action='append', help="episode to run (repeatable; default all; 'best' = the table's best episode)"
    )
    parser.add_argument(
        '--mode', choices=('lockstep', 'realtime'), default='lockstep', help='frame by frame, or at --rate'
    )
    parser.add_argument('--rate', type=float, default=10.0, help='frames per second in realtime mode')
    parser.add_argument('--agents', type=positive_int, help='robots or fingertips (default: the run\'s, or 2)')
    parser.add_argument(
        '--output-dir', help='where the bag and the logs go (default: TARGET/deployment, or beside a table file)'
    )
    parser.add_argument('--gif', action='store_true', help='also draw each episode as <output-dir>/episode<E>.gif')
    parser.add_argument('--no-progress', action='store_true', help='no progress bar')
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``ros2 run ebts_sim deploy``."""
    args = build_parser().parse_args(argv)
    if not os.path.lexists(args.target):  # as bag, replay and table say it, with their status
        return fail('deploy', f'{args.target}: no such file or directory', 1)
    try:
        target = resolve_target(args.target, args.agents)
    except (DeploymentError, TableFileError, ValueError) as exc:
        return fail('deploy', exc, 2)
    episodes_total = target.params.episodes
    try:
        episodes = [best_episode(target) if e == 'best' else int(e) for e in args.episode or range(episodes_total)]
    except ValueError:
        return fail('deploy', f"--episode takes an integer or 'best', got {args.episode}", 2)
    bad = [e for e in episodes if not 0 <= e < episodes_total]
    if bad:
        return fail('deploy', f'episode must be 0..{episodes_total - 1}, got {bad[0]}', 2)
    if not args.rate > 0:
        return fail('deploy', f'--rate must be > 0, got {args.rate}', 2)
    source = Path(args.target)
    out = Path(args.output_dir) if args.output_dir else (source if source.is_dir() else source.parent) / 'deployment'
    if (out / 'metadata.yaml').exists():
        return fail('deploy', f'{out} holds a deployment already (choose --output-dir)', 2)
    try:
        stop = init_without_signal_handlers([])
    except DdsSettingsError as exc:
        return fail('deploy', exc, 2)
    frames = target.params.scoring.frames * len(episodes)
    bar = progress_bar(
        frames, f'deploy {target.task} x{target.agents} ({args.mode})', 'frame', shown=not args.no_progress
    )
    try:
        result = deploy(target, episodes, args.mode, out, args.rate, progress=bar.update, stop=stop)
    except DeploymentError as exc:
        return fail('deploy', exc, 1)
    except OSError as exc:  # the bag or a picture cannot be written (a full disk, say)
        return fail('deploy', describe_os_error(exc), 1)
    finally:
        bar.close()
        rclpy.try_shutdown()
    for i, ref in enumerate(result.reference):
        print(fitness_line(result.episodes[i] if i < len(result.episodes) else None, ref))
    deployed = sum(e.result.e1 + e.result.e2 for e in result.episodes)
    evaluated = sum(r.e1 + r.e2 for r in result.reference)
    print(f'fitness: deployed {deployed:.6f}, evaluator {evaluated:.6f}; bag: {result.bag_dir.resolve()}')
    if args.gif and result.difference is None:
        for path in episode_gifs(target, result):
            print(f'picture: {path.resolve()}')
    if result.difference is None:
        print('the deployment reproduces the evaluator exactly (sensor bits, poses, E1, E2 at every frame)')
        return 0
    if args.mode == 'realtime':
        print(f'realtime is not lockstep, so it may differ: {result.difference}')
        return 0
    return fail('deploy', f'the deployment differs from the evaluator: {result.difference}', 1)


if __name__ == '__main__':
    sys.exit(main())
