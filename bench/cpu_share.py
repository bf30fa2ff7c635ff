#!/usr/bin/env python3
"""Benchmark tool: who uses the CPU of a run over ROS, and how long each thread waited for a core.

A real coordinator with local workers runs on its own ROS domain (loopback
only). From generation ``--from`` on, until the last generation but one,
this tool reads once a second the scheduler's accounting of every thread of
the coordinator and its workers (Linux ``/proc/<pid>/task/<tid>/schedstat``:
time on a CPU, and time spent runnable on a run queue, waiting for a core).
Per thread and generation it prints both. A worker's wait is the CPU that
something else on the machine took while the worker had work to do: on a
machine with a core per worker, mostly the coordinator. Unlike a wall-clock
rate, it does not move when the machine's cores themselves run slower.

Usage: bench/cpu_share.py [--task collective] [--agents 2] [--generations 60] [--workers 2] [--population 10]
                          [--seed 11] [--skip] [--from 5]
Skipping is off unless ``--skip``. The last line is one JSON object (also
bench/results/cpu_share.json): per generation (ms), the coordinator's main
thread's CPU and wait, and each worker's main thread's CPU and wait.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

from bench_results import write_result
from bench_runs import add_run_options, coordinator_argv
from ebts_ga.child_processes import start_child
from ebts_ga.ros.domains import reserved_domain_id


def _children(pid: int) -> list[int]:
    out = []
    for entry in Path('/proc').iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / 'stat').read_text().rsplit(')', 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                out.append(int(entry.name))
    return out


def _threads(root: int) -> dict[Path, str]:
    """The schedstat file of each thread of the run's processes, as 'coordinator:<thread>' or 'worker<k>:<thread>'."""
    processes, todo = [], [root]
    while todo:  # ros2 run starts the node as a child; the node starts the workers
        pid = todo.pop()
        processes.append(pid)
        todo += _children(pid)
    names: dict[Path, str] = {}
    workers = 0
    for pid in sorted(processes):
        try:
            command = Path(f'/proc/{pid}/cmdline').read_bytes().decode(errors='replace')
        except OSError:
            continue
        if 'coordinator' in command:
            kind = 'coordinator'
        elif 'worker' in command:
            kind, workers = f'worker{workers}', workers + 1
        else:
            continue
        for task in Path(f'/proc/{pid}/task').iterdir():
            try:
                thread = (task / 'comm').read_text().strip()
            except OSError:
                continue
            main = task.name == str(pid)
            names[task / 'schedstat'] = f'{kind}:{"main" if main else thread}'
    return names


def _read(files: dict[Path, str]) -> dict[Path, tuple[int, int]]:
    out = {}
    for f in files:
        try:
            on_cpu, waiting = f.read_text().split()[:2]
        except (OSError, ValueError):
            continue
        out[f] = (int(on_cpu), int(waiting))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_run_options(parser)
    parser.add_argument(
        '--from', dest='start', type=int, default=5, help='first generation counted (start-up left out)'
    )
    args = parser.parse_args()
    if args.generations < args.start + 3:
        raise SystemExit(f'--generations must be at least --from + 3 ({args.start + 3})')
    argv = coordinator_argv(args, run_id='cpu-share')
    with tempfile.TemporaryDirectory(prefix='ebts-bench-cpu-') as out, reserved_domain_id() as domain:
        history = Path(out) / 'cpu-share' / 'history.jsonl'

        def completed() -> int:
            try:
                return len(history.read_text().splitlines())
            except OSError:
                return 0

        log = Path(out) / 'coordinator.log'
        proc = start_child([*argv, '-p', f'output_dir:={out}'], log, env=dict(os.environ, ROS_DOMAIN_ID=str(domain)))
        try:
            while completed() < args.start and proc.poll() is None:
                time.sleep(0.2)
            files = _threads(proc.pid)
            first, first_done = _read(files), completed()
            last, last_done = first, first_done
            while proc.poll() is None:
                time.sleep(1.0)  # seldom: this tool's own reads take CPU too
                done = completed()
                if done < args.generations:
                    last, last_done = _read(files), done
            proc.wait(timeout=60)
            output = log.read_text(errors='replace')
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
    if proc.returncode != 0:
        raise SystemExit(f'coordinator failed:\n{output[-3000:]}')
    n = last_done - first_done
    if n < 1:
        raise SystemExit('no generation completed between the first and the last reading')
    rows = sorted(
        (
            (files[f], (last[f][0] - first[f][0]) / 1e6 / n, (last[f][1] - first[f][1]) / 1e6 / n)
            for f in last
            if f in first
        ),
        key=lambda r: -r[1],
    )
    print(
        f'{args.task}, {args.agents} agents, N = {args.population}, {args.workers} workers, generations '
        f'{first_done}..{last_done - 1} ({n}), ms per generation:'
    )
    for name, on_cpu, waiting in rows:
        if on_cpu >= 0.05 or waiting >= 0.05:
            print(f'  {name:32s} on a CPU {on_cpu:8.2f}   waiting for one {waiting:7.2f}')
    main_threads = {name: (round(c, 2), round(w, 2)) for name, c, w in rows if name.endswith(':main')}
    coordinator = main_threads.get('coordinator:main', (0.0, 0.0))
    workers = [main_threads[k] for k in sorted(main_threads) if k.startswith('worker')]
    write_result(
        'cpu_share',
        {
            'generations': n,
            'coordinator_cpu_ms': coordinator[0],
            'coordinator_wait_ms': coordinator[1],
            'workers_cpu_ms': [c for c, _ in workers],
            'workers_wait_ms': [w for _, w in workers],
            'all_threads_cpu_ms': round(sum(c for _, c, _ in rows), 2),
            'workers': args.workers,
            'skip': args.skip,
        },
    )


if __name__ == '__main__':
    main()
