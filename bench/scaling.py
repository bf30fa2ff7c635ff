#!/usr/bin/env python3
"""Benchmark: how an evaluation's cost grows with the batch (population) and the number of agents.

In this process, no ROS: each task's evaluator simulates batches of random
genomes (every episode) of each size in ``--sizes``, for each agent count,
in interleaved rounds (every round printed, medians reported). Reported per
configuration: milliseconds per evaluation (one genome, all episodes) and
microseconds per arena-frame. A batch of N genomes is what one worker
simulates of a generation of population N (2 workers: N / 2 each), so the
rows show what a larger population, or sharing it over more workers, costs.

Usage: bench/scaling.py [--sizes 1 5 10 20 40] [--rounds 3]
The last line is one JSON object: {"<task>-<agents>-<size>": ms per evaluation (median), ...}
with every round under "rounds"; a copy goes to bench/results/scaling.json.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from as_workers import run_as_workers
from bench_results import write_result
from ebts_sim.evaluators import make_evaluator

CONFIGURATIONS = (('collective', 2), ('collective', 4), ('hand', 2), ('hand', 4))


def main() -> None:
    run_as_workers()
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--sizes', type=int, nargs='+', default=[1, 5, 10, 20, 40])
    parser.add_argument('--rounds', type=int, default=3)
    args = parser.parse_args()
    # One evaluator per batch size: a world keeps the arena slots of its largest batch, and stepping
    # idle ones would charge a small batch for a big one's arenas (as a worker's world does).
    evaluators = {(c, size): make_evaluator(*c) for c in CONFIGURATIONS for size in args.sizes}
    rng = np.random.default_rng(0)
    genomes = {
        c: rng.integers(0, 2, (max(args.sizes), evaluators[c, args.sizes[0]].spec.genome_length), dtype=np.uint8)
        for c in CONFIGURATIONS
    }
    for (c, size), e in evaluators.items():  # build the arena slots outside the timing
        e.evaluate(genomes[c][:size])
    rounds: dict[str, list[float]] = {}
    for r in range(args.rounds):
        line = []
        for (task, agents), size in ((c, size) for c in CONFIGURATIONS for size in args.sizes):
            started = time.perf_counter()
            evaluators[(task, agents), size].evaluate(genomes[task, agents][:size])
            ms = (time.perf_counter() - started) / size * 1e3
            rounds.setdefault(f'{task}-{agents}-{size}', []).append(ms)
            line.append(f'{task}/{agents}/{size} {ms:.1f}')
        print(f'round {r + 1} (ms per evaluation): ' + ', '.join(line), flush=True)
    frames = {c: e.scoring.frames * e.episodes_per_evaluation for (c, _), e in evaluators.items()}
    print(f'medians of {args.rounds} rounds, ms per evaluation (us per arena-frame):')
    print('  task        agents ' + ''.join(f'{f"N={s}":>16}' for s in args.sizes))
    for task, agents in CONFIGURATIONS:
        cells = []
        for size in args.sizes:
            ms = statistics.median(rounds[f'{task}-{agents}-{size}'])
            cells.append(f'{ms:7.1f} ({ms * 1e3 / frames[task, agents]:5.1f})')
        print(f'  {task:11s} {agents:6d} ' + ''.join(f'{c:>16}' for c in cells))
    result: dict[str, object] = {k: round(statistics.median(v), 3) for k, v in rounds.items()}
    result['rounds'] = {k: [round(x, 3) for x in v] for k, v in rounds.items()}
    write_result('scaling', result)
    for e in evaluators.values():
        e.close()


if __name__ == '__main__':
    main()
