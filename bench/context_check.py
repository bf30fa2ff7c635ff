#!/usr/bin/env python3
"""Check whether an episode's outcome depends on the batch it runs in, or on its world's history.

Skipping and "the same result whatever the workers" rest on it: an episode
must compute bit-identically in any arena slot, beside any other episodes,
after any earlier batches. This runs a GA in-process (paper settings, no
skipping). Evaluator A evaluates each generation as one batch, as the
in-process ``evolve`` does; evaluator B evaluates a random share of the same
episodes, shuffled, in batches of random size (1-47 arenas), as workers get
them. Every episode B simulates is compared, by the bits of E1 and E2, with
A's. A mismatch names the generation, genome, episode and both values.

Usage: bench/context_check.py [--task collective] [--agents 4] [--generations 400] [--seed 1]
The last line is one JSON object with checked, mismatches and seconds; a copy
goes to bench/results/context_check_<task>_<agents>.json. One core, about
2 s per generation for 4 robots.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from as_workers import run_as_workers
from bench_results import write_result
from ebts_ga.core import GAConfig, SimpleGA
from ebts_ga.run.scheduler import by_genome
from ebts_sim.evaluators import make_evaluator


def main() -> None:
    run_as_workers()
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--task', default='collective')
    parser.add_argument('--agents', type=int, default=4)
    parser.add_argument('--generations', type=int, default=400)
    parser.add_argument('--seed', type=int, default=1)
    args = parser.parse_args()
    whole, shared = make_evaluator(args.task, args.agents, {}), make_evaluator(args.task, args.agents, {})
    episodes = whole.episodes_per_evaluation
    ga = SimpleGA(GAConfig(genome_length=whole.spec.genome_length, seed=args.seed))
    rng = np.random.default_rng(99)
    checked = mismatches = 0
    started = time.perf_counter()
    for generation in range(args.generations):
        population = ga.ask()
        reference = whole.evaluate(population)
        jobs = [(i, e) for i in range(len(population)) for e in range(episodes)]
        rng.shuffle(jobs)
        jobs = jobs[: rng.integers(1, len(jobs) + 1)]
        while jobs:
            size = int(rng.integers(1, 48))
            part, jobs = jobs[:size], jobs[size:]
            work = by_genome([int(i) * episodes + int(e) for i, e in part], episodes)  # as a worker groups its share
            indices = [i for i, _ in work]
            batch = shared.evaluate_episodes(population[indices], [chosen for _, chosen in work])
            for i, evaluation in zip(indices, batch.evaluations, strict=True):
                for got in evaluation.episodes:
                    checked += 1
                    want = reference.evaluations[i].episodes[got.episode]
                    if (got.e1, got.e2) != (want.e1, want.e2):
                        mismatches += 1
                        print(
                            f'generation {generation} genome {i} episode {got.episode}: batch of {len(part)} gave '
                            f'E1 {got.e1!r} E2 {got.e2!r}, the whole generation {want.e1!r} {want.e2!r}',
                            flush=True,
                        )
        ga.tell([e.fitness for e in reference.evaluations])
        if generation % 25 == 0 or generation == args.generations - 1:
            best = max(e.fitness for e in reference.evaluations)
            print(
                f'generation {generation}: best {best:.1f}, {checked} episodes checked, {mismatches} mismatches, '
                f'{time.perf_counter() - started:.0f} s',
                flush=True,
            )
    whole.close()
    shared.close()
    write_result(
        f'context_check_{args.task}_{args.agents}',
        {
            'task': args.task,
            'agents': args.agents,
            'generations': args.generations,
            'checked': checked,
            'mismatches': mismatches,
            'seconds': round(time.perf_counter() - started, 1),
        },
    )


if __name__ == '__main__':
    main()
