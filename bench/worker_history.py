#!/usr/bin/env python3
"""Replay one local worker's share of a recorded run through one evaluator, in order.

Finds episodes whose outcome depended on the worker's history. It
rebuilds, from RUN's bag, the episodes each generation simulated (those not
reused) and the share the scheduler gives the first of 2 idle workers (the
first half, rounded up, of the sorted (genome, episode) units; ``--second``:
the rest), evaluates them as that worker did (slices of 10 genomes), and
compares every outcome by its bits with RUN's record and with REFERENCE's
(e.g. the same seed run with skipping off). Valid for runs in which both
workers were idle at the start of every generation (2 local workers, no
failures); the replay then reproduces the record exactly.

Usage: bench/worker_history.py RUN REFERENCE [--second] [--until G]
Prints each episode that differs and a summary line.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np

from as_workers import run_as_workers
from ebts_ga.recording.bag_files import open_bag
from ebts_ga.run.scheduler import by_genome
from ebts_sim.evaluators import make_evaluator


def individuals(run: Path, until: int) -> dict[tuple[int, int], dict]:
    """(generation, index) -> the recorded Individual, as plain data."""
    bag, out = open_bag(run), {}
    for message in bag.topic_messages('/ebts/individuals'):
        value = bag.decode(message)
        if value['generation'] <= until:
            out[(value['generation'], value['index'])] = value
    return out


def main() -> None:
    run_as_workers()
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('run', type=Path)
    parser.add_argument('reference', type=Path)
    parser.add_argument('--second', action='store_true', help="the second worker's share")
    parser.add_argument('--until', type=int, default=10**9, help='last generation to replay')
    args = parser.parse_args()
    config = json.loads((args.run / 'run.json').read_text())
    run, reference = individuals(args.run, args.until), individuals(args.reference, args.until)
    evaluator = make_evaluator(config['task'], int(config['agents']), config['task_params'])
    per_genome = evaluator.episodes_per_evaluation
    simulated_units: dict[int, list[int]] = {}  # generation -> its simulated (genome, episode) units
    for (generation, i), v in run.items():
        units = simulated_units.setdefault(generation, [])
        units += [i * per_genome + e['episode'] for e in v['episodes'] if not e['reused']]
    unlike_record = unlike_reference = simulated = 0
    started = time.perf_counter()
    for generation in range(max(simulated_units) + 1):
        units = sorted(simulated_units.get(generation, []))
        half = math.ceil(len(units) / 2)
        share = dict(by_genome(units[half:] if args.second else units[:half], per_genome))
        genomes = list(share)
        for start in range(0, len(genomes), 10):  # the worker's slice_genomes
            part = genomes[start : start + 10]
            bits = [np.frombuffer(bytes(run[(generation, i)]['bits']), dtype=np.uint8) for i in part]
            batch = evaluator.evaluate_episodes(bits, [share[i] for i in part])
            for i, evaluation in zip(part, batch.evaluations, strict=True):
                for got in evaluation.episodes:
                    simulated += 1
                    recorded = run[(generation, i)]['episodes'][got.episode]
                    other = reference[(generation, i)]['episodes'][got.episode]
                    same_record = (got.e1, got.e2) == (recorded['e1'], recorded['e2'])
                    same_reference = (got.e1, got.e2) == (other['e1'], other['e2'])
                    unlike_record += not same_record
                    unlike_reference += not same_reference
                    if not (same_record and same_reference):
                        print(
                            f'generation {generation} genome {i} episode {got.episode} (batch of '
                            f'{sum(len(e) for e in share.values())}): replay E1 {got.e1!r}, record {recorded["e1"]!r}, '
                            f'reference {other["e1"]!r}',
                            flush=True,
                        )
        if generation % 100 == 0:
            print(f'generation {generation}: {simulated} episodes, {time.perf_counter() - started:.0f} s', flush=True)
    evaluator.close()
    print(f'{simulated} episodes replayed: {unlike_record} unlike the record, {unlike_reference} unlike the reference')


if __name__ == '__main__':
    main()
