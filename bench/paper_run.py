#!/usr/bin/env python3
"""Benchmark: paper-scale runs over ROS, with evaluation skipping on and off, for both tasks.

Per task, 4 agents at the paper's generation count (collective 2,000, hand
1,000; N = 10, the paper's GA settings), 2 local workers, seed 1, by default.
Each run is a real ``ros2 run ebts_ga coordinator`` on its own ROS domain
(loopback only), timed from start to exit. With skipping on and off, the two
runs must record bit-identical fitness for every individual of every
generation (read back from their bags); the benchmark fails otherwise.
``--skipping on`` runs only the skipping run (for timing against another
commit: bench/alternate.py).

Usage: bench/paper_run.py [--task both|collective|hand] [--agents 4] [--generations G] [--workers 2] [--seed 1]
                          [--skipping both|on] [--keep DIR]
The last line is one JSON object with paper_run_s (and, with skipping both,
paper_run_s_no_skip and identical), skipped_fraction (of the episodes) and
skipped_evaluations_fraction per task; a copy goes to
bench/results/paper_run[_<task>].json.
One round only: a run takes minutes, and the runs follow each other on the same machine.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

from rosbags.highlevel import AnyReader

from bench_results import write_result
from ebts_ga.child_processes import run_child
from ebts_ga.ros.domains import reserved_domain_id

PAPER_GENERATIONS = {'collective': 2000, 'hand': 1000}
BEST: dict[str, float] = {}  # each task's final best fitness, from its last run


def run(args: argparse.Namespace, task: str, skip: bool, out_dir: Path) -> tuple[float, list[tuple], int, int, int]:
    """(wall seconds, (generation, index, fitness bits) of every individual, evaluations, simulations, episodes).

    ``simulations``: evaluations with at least one episode simulated; ``episodes``: episodes simulated.
    The run's final best fitness goes to ``BEST[task]``.
    """
    run_id = f'{task}-skip' if skip else f'{task}-noskip'
    params = {
        'task': task,
        'agents': args.agents,
        'generations': args.generations or PAPER_GENERATIONS[task],
        'workers': args.workers,
        'seed': args.seed,
        'output_dir': str(out_dir),
        'run_id': run_id,
        'skip_evaluations': 'true' if skip else 'false',
        'progress': 'false',
    }
    argv = ['ros2', 'run', 'ebts_ga', 'coordinator', '--ros-args']
    for key, value in params.items():
        argv += ['-p', f'{key}:={value}']
    with reserved_domain_id() as domain:
        started = time.perf_counter()
        done = run_child(argv, env=dict(os.environ, ROS_DOMAIN_ID=str(domain)))
        wall = time.perf_counter() - started
    if done.returncode != 0:
        raise SystemExit(f'coordinator failed:\n{done.stderr[-3000:]}')
    individuals, last = [], None
    with AnyReader([out_dir / run_id]) as reader:
        for connection, _, raw in reader.messages():
            if connection.topic == '/ebts/individuals':
                i = reader.deserialize(raw, connection.msgtype)
                individuals.append((i.generation, i.index, float(i.fitness).hex()))
            elif connection.topic == '/ebts/generation_stats':
                last = reader.deserialize(raw, connection.msgtype)
    assert last is not None
    BEST[task] = float(last.best)
    return wall, individuals, int(last.evaluations), int(last.simulations), int(last.simulated_episodes)


def measure(args: argparse.Namespace, task: str, out_dir: Path) -> dict:
    """One task's runs (skipping on, and off unless ``--skipping on``), printed; its result."""
    generations = args.generations or PAPER_GENERATIONS[task]
    skip_s, skip_individuals, evaluations, simulations, episodes = run(args, task, True, out_dir)
    print(
        f'{task}, skipping on:  {skip_s:8.1f} s, {simulations} of {evaluations} evaluations simulated '
        f'({episodes} of {8 * evaluations} episodes)',
        flush=True,
    )
    result = {
        'task': task,
        'agents': args.agents,
        'generations': generations,
        'paper_run_s': round(skip_s, 1),
        'best': BEST[task],
        'skipped_fraction': round(1 - episodes / (8 * evaluations), 4),  # of the episodes (the work)
        'skipped_evaluations_fraction': round(1 - simulations / evaluations, 4),
    }
    if args.skipping == 'on':
        return result
    plain_s, plain_individuals, plain_evaluations, plain_simulations, plain_episodes = run(args, task, False, out_dir)
    print(
        f'{task}, skipping off: {plain_s:8.1f} s, {plain_simulations} of {plain_evaluations} simulated '
        f'({plain_episodes} episodes)',
        flush=True,
    )
    identical = skip_individuals == plain_individuals
    print(
        f'{task}, {args.agents} agents, {generations} generations, {args.workers} workers, seed {args.seed}: '
        f'{plain_s / skip_s:.2f}x faster with skipping; every fitness identical: {identical}',
        flush=True,
    )
    result |= {'paper_run_s_no_skip': round(plain_s, 1), 'identical': identical}
    if not identical:
        first = next(
            (a, b) for a, b in zip(skip_individuals, plain_individuals, strict=False) if a != b
        )  # (generation, index, fitness as hex) with skipping on, off
        print(f'{task}: skipping changed a fitness: first difference {first[0]} (on) against {first[1]} (off)')
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--task', default='both', choices=['both', *PAPER_GENERATIONS])
    parser.add_argument('--agents', type=int, default=4)
    parser.add_argument('--generations', type=int, help="default: the paper's (collective 2000, hand 1000)")
    parser.add_argument('--workers', type=int, default=2)
    parser.add_argument('--seed', type=int, default=1)
    parser.add_argument('--skipping', default='both', choices=['both', 'on'], help='both: on and off, compared')
    parser.add_argument('--keep', type=Path, help='keep the runs (their bags) in this directory')
    args = parser.parse_args()
    tasks = list(PAPER_GENERATIONS) if args.task == 'both' else [args.task]
    results = {}
    with tempfile.TemporaryDirectory(prefix='ebts-paper-') as scratch:
        for task in tasks:
            results[task] = measure(args, task, args.keep or Path(scratch))
    name = 'paper_run' if args.task == 'both' else f'paper_run_{args.task}'
    write_result(name, results[tasks[0]] if len(tasks) == 1 else results)
    if any(r.get('identical') is False for r in results.values()):
        raise SystemExit('skipping changed a fitness (see above)')


if __name__ == '__main__':
    main()
