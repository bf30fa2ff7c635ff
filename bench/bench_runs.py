"""What the benchmarks that run a real coordinator share: their options, its command line, its rate."""

from __future__ import annotations

import argparse
from pathlib import Path

from rosbags.highlevel import AnyReader


def add_run_options(parser: argparse.ArgumentParser, generations: int = 60) -> None:
    """The options of the run a benchmark starts (task, agents, generations, workers, N, seed, skipping)."""
    parser.add_argument('--task', default='collective')
    parser.add_argument('--agents', type=int, default=2)
    parser.add_argument('--generations', type=int, default=generations)
    parser.add_argument('--workers', type=int, default=2)
    parser.add_argument('--population', type=int, default=10)
    parser.add_argument('--seed', type=int, default=11)
    parser.add_argument('--skip', action='store_true', help='evaluation skipping on (off by default)')


def coordinator_argv(args: argparse.Namespace, **extra: object) -> list[str]:
    """``ros2 run ebts_ga coordinator`` with those options and local workers, no progress bar, and ``extra``."""
    params: dict[str, object] = {
        'task': args.task,
        'agents': args.agents,
        'generations': args.generations,
        'workers': args.workers,
        'population': args.population,
        'seed': args.seed,
        'skip_evaluations': 'true' if args.skip else 'false',
        'progress': 'false',
        **extra,
    }
    argv = ['ros2', 'run', 'ebts_ga', 'coordinator', '--ros-args']
    for key, value in params.items():
        argv += ['-p', f'{key}:={value}']
    return argv


def recorded_rate(run_dir: Path) -> float:
    """Evaluations per second a run recorded, from the end of its first generation to the end of its last.

    Read from its GenerationStats (rosbags), so process start-up and discovery are left out.
    """
    stats = []
    with AnyReader([run_dir]) as reader:
        for connection, _, raw in reader.messages():
            if connection.topic == '/ebts/generation_stats':
                stats.append(reader.deserialize(raw, connection.msgtype))
    first, last = stats[0], stats[-1]
    return float((last.evaluations - first.evaluations) / (last.elapsed_s - first.elapsed_s))
