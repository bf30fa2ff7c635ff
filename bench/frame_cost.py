#!/usr/bin/env python3
"""Benchmark: a frame's fixed work, and what it leaves two workers at most.

In this process, no ROS: the collective evaluator simulates batches of
copies of one random genome (every episode), 1, 5 and 10 copies by default
(8, 40 and 80 arenas for 8 episodes), in interleaved rounds, timed with
process time. Copies make every arena the same work, so the batches differ
in their number of arenas alone. Reported per batch size: microseconds per
frame (every round printed, medians reported); from the two largest sizes,
the cost per arena-frame and the fixed part of a frame (what a frame costs
whatever its arenas: numpy calls on small arrays, PyBullet's cost per call);
and the largest batch's time against the half-size one's: the most two
workers can reach against one process at that population, since each of
them pays the fixed part in full for half the arenas.

Usage: bench/frame_cost.py [--agents 2] [--copies 1 5 10] [--rounds 5] [--seed 0]
The last line is one JSON object (also bench/results/frame_cost.json) with
us_per_frame (median per copies), every_round, us_per_arena_frame,
fixed_us_per_frame and two_worker_ceiling.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from as_workers import run_as_workers
from bench_results import write_result
from ebts_sim.evaluators import make_evaluator


def main() -> None:
    run_as_workers()
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--agents', type=int, default=2)
    parser.add_argument('--copies', type=int, nargs='+', default=[1, 5, 10])
    parser.add_argument('--rounds', type=int, default=5)
    parser.add_argument('--seed', type=int, default=0)
    args = parser.parse_args()
    evaluator = make_evaluator('collective', args.agents, {})
    genome = np.random.default_rng(args.seed).integers(0, 2, evaluator.spec.genome_length, dtype=np.uint8)
    frames = evaluator.scoring.frames
    rounds: dict[int, list[float]] = {c: [] for c in args.copies}
    for r in range(args.rounds):
        for copies in args.copies:
            started = time.process_time()
            evaluator.evaluate(np.repeat(genome[None], copies, axis=0))
            rounds[copies].append((time.process_time() - started) / frames * 1e6)
        print(f'round {r + 1}: ' + ', '.join(f'{c} copies {rounds[c][-1]:.1f}' for c in args.copies) + ' us per frame')
    evaluator.close()
    median = {c: statistics.median(v) for c, v in rounds.items()}
    arenas = {c: c * evaluator.episodes_per_evaluation for c in args.copies}
    small, large = sorted(args.copies)[-2:]
    per_arena = (median[large] - median[small]) / (arenas[large] - arenas[small])
    fixed = median[small] - per_arena * arenas[small]
    # the half-size batch as measured where it was run, else from the fit
    half = median[large // 2] if large % 2 == 0 and large // 2 in median else fixed + per_arena * arenas[large] / 2
    ceiling = median[large] / half
    print(f'collective, {args.agents} agents, medians of {args.rounds} rounds:')
    for c in args.copies:
        print(f'  {arenas[c]:4d} arenas  {median[c]:8.1f} us per frame')
    print(f'  per arena-frame {per_arena:.2f} us; fixed part of a frame {fixed:.1f} us')
    print(f'  {arenas[large]} arenas in one process against two halves at once: at most {ceiling:.3f}x')
    write_result(
        'frame_cost',
        {
            'us_per_frame': {str(arenas[c]): round(median[c], 1) for c in args.copies},
            'every_round': {str(arenas[c]): [round(v, 1) for v in rounds[c]] for c in args.copies},
            'us_per_arena_frame': round(per_arena, 2),
            'fixed_us_per_frame': round(fixed, 1),
            'two_worker_ceiling': round(ceiling, 3),
            'agents': args.agents,
            'rounds': args.rounds,
        },
    )


if __name__ == '__main__':
    main()
