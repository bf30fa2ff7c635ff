#!/usr/bin/env python3
"""Benchmark: lockstep frames per second of a live world with agent processes over loopback DDS.

A world (``ebts_sim world``, lockstep, no markers) and one ``ebts_ga agent``
process per robot run an evolved-looking table (fixed seed) on their own ROS
domain; the rate is the world's own count of frames over the wall time from
its first frame to its last (process start-up and discovery are left out).
For scale, the in-process evaluator's frames per second on one arena.
Rounds interleave 2 agents, 4 agents and the evaluator; every round is
printed, and the medians are reported.

Usage: bench/deploy.py [--rounds 3] [--episodes 2]
The last line is one JSON object with lockstep_frames_per_s_2_agents,
lockstep_frames_per_s_4_agents and evaluator_frames_per_s (medians); a copy
goes to bench/results/deploy.json. Target: >= 200 lockstep frames/s with 2
agents, so that an 8-episode check of a table takes under 12 s.
"""

from __future__ import annotations

import argparse
import os
import re
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from as_workers import run_as_workers
from bench_results import write_result
from ebts_ga.child_processes import run_child, start_child
from ebts_ga.core import COLLECTIVE, BehaviorTable, TableRecord, save_table
from ebts_ga.core.tasks import CollectiveParams
from ebts_ga.ros.domains import reserved_domain_id
from ebts_sim.evaluators import make_evaluator

RATE = re.compile(r'(\d+) frames in ([0-9.]+) s')


def lockstep_rate(table: Path, agents: int, episodes: int, logs: Path) -> float:
    with reserved_domain_id() as domain:
        env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
        agent = ['ros2', 'run', 'ebts_ga', 'agent', '--ros-args', '-p', f'table:={table}']
        procs = [start_child([*agent, '-r', f'__ns:=/robot{i + 1}'], env=env) for i in range(agents)]
        try:
            log = logs / f'world{agents}.log'
            world = ['ros2', 'run', 'ebts_sim', 'world', '--ros-args', '-p', f'agents:={agents}']
            world += ['-p', f"episodes:='{','.join(str(e) for e in range(episodes))}'", '-p', 'markers:=false']
            done = run_child(world, env=env, timeout=600)
            log.write_text(done.stdout + done.stderr)
            done.check_returncode()
            frames, seconds = RATE.search(log.read_text()).groups()
            return int(frames) / float(seconds)
        finally:
            for p in procs:
                p.terminate()
            for p in procs:
                p.wait(10)


def evaluator_rate(genome: np.ndarray, episodes: int) -> float:
    evaluator = make_evaluator('collective', 2)
    start = time.perf_counter()
    for e in range(episodes):
        evaluator.evaluate([genome], episodes=[e])
    elapsed = time.perf_counter() - start
    evaluator.close()
    return 270 * episodes / elapsed


def main() -> None:
    run_as_workers()
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--rounds', type=int, default=3)
    parser.add_argument('--episodes', type=int, default=2)
    args = parser.parse_args()
    genome = np.random.default_rng(5).integers(0, 2, 128).astype(np.uint8)
    rounds: dict[str, list[float]] = {'2 agents': [], '4 agents': [], 'evaluator': []}
    with tempfile.TemporaryDirectory() as tmp:
        record = TableRecord(BehaviorTable(COLLECTIVE, genome), None, {}, None, CollectiveParams().readings())
        table = save_table(Path(tmp) / 'table.json', record)
        print(f'{"round":>5} | {"lockstep, 2 agents":>18} | {"lockstep, 4 agents":>18} | {"evaluator":>10}  (frames/s)')
        for r in range(1, args.rounds + 1):
            rounds['2 agents'].append(lockstep_rate(table, 2, args.episodes, Path(tmp)))
            rounds['4 agents'].append(lockstep_rate(table, 4, args.episodes, Path(tmp)))
            rounds['evaluator'].append(evaluator_rate(genome, args.episodes))
            print(
                f'{r:>5} | {rounds["2 agents"][-1]:>18.1f} | {rounds["4 agents"][-1]:>18.1f} | '
                f'{rounds["evaluator"][-1]:>10.1f}',
                flush=True,
            )
    medians = {k: statistics.median(v) for k, v in rounds.items()}
    print(f'median | {medians["2 agents"]:>17.1f} | {medians["4 agents"]:>18.1f} | {medians["evaluator"]:>10.1f}')
    print(f'8-episode lockstep check with 2 agents: {8 * 270 / medians["2 agents"]:.1f} s of frames')
    write_result(
        'deploy',
        {
            'lockstep_frames_per_s_2_agents': round(medians['2 agents'], 1),
            'lockstep_frames_per_s_4_agents': round(medians['4 agents'], 1),
            'evaluator_frames_per_s': round(medians['evaluator'], 1),
            'rounds': {k: [round(x, 1) for x in v] for k, v in rounds.items()},
        },
    )


if __name__ == '__main__':
    main()
