#!/usr/bin/env python3
"""Benchmark: two workers, one slowed by a CPU-bound competitor on its core: shares by speed against equal ones.

Two ``ebts_sim worker`` processes are pinned to one core each; a third
process, a busy loop, is pinned to the second worker's core, so that worker
gets about half a core. A real coordinator (no local workers,
``min_workers:=2``, skipping off) runs the same seeded evolution on its own
ROS domain (loopback only), once with ``share_by_speed:=true`` (the
default: each worker's share follows its measured rate) and once with
``share_by_speed:=false`` (equal shares), in alternating order. Its rate is
read from the GenerationStats it recorded (first generation's end to the
last's, so start-up is left out). With equal shares every generation waits
for the slowed worker's half.

Usage: bench/slow_worker.py [--generations 30] [--population 10] [--agents 2] [--seed 11] [--rounds 3]
Every round is printed. The last line is one JSON object with
evals_per_s_by_speed and evals_per_s_equal_shares (medians), ratio (median
of the per-round ratios by speed / equal) and every_round; a copy goes to
bench/results/slow_worker.json.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
from pathlib import Path

from bench_results import write_result
from bench_runs import add_run_options, coordinator_argv, recorded_rate
from ebts_ga.child_processes import on_core, run_child, start_child, stop_children
from ebts_ga.ros.domains import reserved_domain_id


def slowed_run_rate(args: argparse.Namespace, cores: list[int], share_by_speed: bool, out: Path) -> float:
    """Evaluations/s of a run whose second worker shares its core with a busy loop."""
    run_id = f'slow-{"speed" if share_by_speed else "equal"}'
    with reserved_domain_id() as domain:
        env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
        children = [
            start_child(
                ['ros2', 'run', 'ebts_sim', 'worker', '--ros-args', '-p', f'worker_id:=core{core}'],
                out / f'{run_id}-worker{core}.log',
                env,
                preexec=on_core(core),
            )
            for core in cores
        ]
        children.append(start_child([sys.executable, '-c', 'while True: pass'], preexec=on_core(cores[1])))
        try:
            argv = coordinator_argv(
                args,
                workers=0,
                min_workers=2,
                share_by_speed='true' if share_by_speed else 'false',
                output_dir=out,
                run_id=run_id,
            )
            done = run_child(argv, env=env, timeout=3600)
        finally:
            stop_children(children)
    if done.returncode != 0:
        raise SystemExit(f'coordinator failed:\n{done.stderr[-3000:]}')
    return recorded_rate(out / run_id)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_run_options(parser, generations=30)
    parser.add_argument('--rounds', type=int, default=3, help='interleaved repetitions; medians count')
    args = parser.parse_args()
    cores = sorted(os.sched_getaffinity(0))[:2]
    if len(cores) < 2:
        raise SystemExit('slow_worker.py needs two cores')
    by_speed: list[float] = []
    equal: list[float] = []
    for round_no in range(args.rounds):
        with tempfile.TemporaryDirectory(prefix='ebts-bench-slow-') as tmp:
            order = (True, False) if round_no % 2 == 0 else (False, True)
            for share_by_speed in order:
                rate = slowed_run_rate(args, cores, share_by_speed, Path(tmp))
                (by_speed if share_by_speed else equal).append(rate)
        print(
            f'round {round_no + 1} ({"by speed" if order[0] else "equal"} first): by speed {by_speed[-1]:.2f}, '
            f'equal shares {equal[-1]:.2f} evaluations/s; ratio {by_speed[-1] / equal[-1]:.2f}',
            flush=True,
        )
    ratio = statistics.median(s / e for s, e in zip(by_speed, equal, strict=True))
    print(
        f'{args.task}, {args.agents} agents, N = {args.population}, {args.generations} generations, second worker '
        f'sharing its core with a busy loop, medians of {args.rounds} rounds: by speed '
        f'{statistics.median(by_speed):.2f}, equal shares {statistics.median(equal):.2f} evaluations/s; '
        f'ratio {ratio:.2f}'
    )
    write_result(
        'slow_worker',
        {
            'evals_per_s_by_speed': round(statistics.median(by_speed), 3),
            'evals_per_s_equal_shares': round(statistics.median(equal), 3),
            'ratio': round(ratio, 3),
            'rounds': args.rounds,
            'every_round': {'by_speed': by_speed, 'equal_shares': equal},
        },
    )


if __name__ == '__main__':
    main()
