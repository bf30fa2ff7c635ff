#!/usr/bin/env python3
"""Benchmark: a campaign with one run at a time against two at once, over the same two workers.

A campaign of one condition (default collective, 2 robots) over 4 seeds, N = 10,
runs with ``--parallel 1`` and ``--parallel 2`` over the same 2 local
workers, on its own ROS domain (loopback only). With N = 10 a generation is
10 evaluations split over 2 workers: each generation waits for the slower
share, and the coordinator's turn between generations leaves the workers
idle; a second run fills those gaps. The wall time of the whole campaign
counts (``experiment`` started to ended, start-up included, as a user
sees it). Both campaigns must give every run the same history.

Usage: bench/campaign_parallel.py [--condition collective:2] [--seeds 1-4] [--generations 100] [--rounds 3]
Rounds interleave the two settings; the summary gives the median of the
per-round ratios (parallel 1 time / parallel 2 time). The last line is one
JSON object (also bench/results/campaign_parallel.json).
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path

from bench_results import write_result
from ebts_ga.child_processes import run_child
from ebts_ga.ros.domains import reserved_domain_id


def campaign_seconds(directory: Path, args: argparse.Namespace, parallel: int) -> float:
    argv = ['ros2', 'run', 'ebts_ga', 'experiment', str(directory), '--conditions', args.condition]
    argv += ['--seeds', args.seeds, '--generations', str(args.generations), '--workers', '2']
    argv += ['--parallel', str(parallel), '--no-progress']
    with reserved_domain_id() as domain:
        env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
        start = time.perf_counter()
        done = run_child(argv, env=env, timeout=3600)
        elapsed = time.perf_counter() - start
    if done.returncode != 0:
        raise SystemExit(f'experiment --parallel {parallel} failed:\n{done.stderr[-3000:]}')
    return elapsed


def histories(directory: Path) -> dict[str, str]:
    return {d.name: (d / 'history.csv').read_text() for d in sorted((directory / 'runs').iterdir())}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--condition', default='collective:2')
    parser.add_argument('--seeds', default='1-4')
    parser.add_argument('--generations', type=int, default=100)
    parser.add_argument('--rounds', type=int, default=3)
    args = parser.parse_args()
    serial, parallel = [], []
    for round_no in range(args.rounds):
        with tempfile.TemporaryDirectory(prefix='ebts-bench-campaign-') as tmp:
            one, two = Path(tmp) / 'p1', Path(tmp) / 'p2'
            first = (1, 2) if round_no % 2 == 0 else (2, 1)  # interleaved: each setting goes first in turn
            times = {}
            for p in first:
                times[p] = campaign_seconds(one if p == 1 else two, args, p)
            if histories(one) != histories(two):
                raise SystemExit('the two campaigns recorded different histories')
        serial.append(times[1])
        parallel.append(times[2])
        print(
            f'round {round_no + 1}: parallel 1 {times[1]:.1f} s, parallel 2 {times[2]:.1f} s, '
            f'ratio {times[1] / times[2]:.3f} (histories identical)',
            flush=True,
        )
    ratio = statistics.median(s / p for s, p in zip(serial, parallel, strict=True))
    print(
        f'{args.condition}, seeds {args.seeds}, {args.generations} generations, 2 workers, medians of '
        f'{args.rounds} rounds: parallel 1 {statistics.median(serial):.1f} s, parallel 2 '
        f'{statistics.median(parallel):.1f} s, parallel 2 is {ratio:.3f}x as fast'
    )
    write_result(
        'campaign_parallel',
        {
            'condition': args.condition,
            'seeds': args.seeds,
            'generations': args.generations,
            'parallel_1_s': [round(x, 2) for x in serial],
            'parallel_2_s': [round(x, 2) for x in parallel],
            'speedup_median': round(ratio, 4),
            'rounds': args.rounds,
        },
    )


if __name__ == '__main__':
    main()
