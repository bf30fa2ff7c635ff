#!/usr/bin/env python3
"""Benchmark: what splitting a generation between two workers costs the simulation itself, without ROS.

In this process, no ROS and no second process: a seeded GA runs on the
collective task (skipping off), and each generation is simulated twice, in
the same order every generation:

* whole: one batch of every genome's every episode, as the in-process loop
  of ``bench/distributed.py`` does;
* halves: the two shares the coordinator's scheduler deals to two idle
  workers of equal speed (the same ``Scheduler``, so the same checkerboard),
  one after the other on a second evaluator, each with its world built
  ahead as a worker builds it between answer and request
  (``BatchEvaluator.prepare``; that time is reported apart).

Times are process times, so the other core's load counts little. Every
episode the halves simulate must score as in the whole batch (else it
stops). Reported, as medians over the generations from the third
on: the whole batch, each half, the halves' sum and the larger half, and
``split_ceiling``: the whole batch over the larger half, the most two
workers can reach against the in-process loop at this population if every
message, wait and recording cost nothing. Each round is a new GA of the
same seed; every round is printed, the summary gives the medians of the
rounds.

Usage: bench/split_cost.py [--agents 2] [--population 10] [--generations 30] [--rounds 3] [--seed 11]
The last line is one JSON object (also bench/results/split_cost.json).
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable, Sequence
from typing import TypeVar

import numpy as np

from as_workers import run_as_workers
from bench_results import write_result
from ebts_ga.core.sga import GAConfig, SimpleGA
from ebts_ga.run.scheduler import Scheduler, by_genome
from ebts_sim.collective import CollectiveEvaluator

T = TypeVar('T')


def halves(genomes: int, episodes: int) -> list[list[tuple[int, list[int]]]]:
    """The two shares (genome, its episodes) the scheduler deals to two idle workers of equal speed."""
    scheduler = Scheduler(max_batch=genomes * episodes, row=episodes)
    for worker in ('a', 'b'):
        scheduler.heartbeat(worker, True, 0.0)
    scheduler.start_generation(0, list(range(genomes * episodes)))
    return [by_genome(assignment.indices, episodes) for assignment in scheduler.assign(0.0)]


def timed(call: Callable[..., T], *args: object) -> tuple[float, T]:
    """(process time in ms, result) of call(*args)."""
    started = time.process_time()
    result = call(*args)
    return (time.process_time() - started) * 1e3, result


def one_round(args: argparse.Namespace) -> dict[str, float]:
    """Medians over generations 2.. of one seeded GA: whole batch, halves, their sum and maximum, prepare."""
    whole_evaluator = CollectiveEvaluator(args.agents)
    half_evaluator = CollectiveEvaluator(args.agents)
    shares = halves(args.population, whole_evaluator.episodes_per_evaluation)
    ga = SimpleGA(GAConfig(genome_length=128, population=args.population, elites=2, mutation_rate=0.01, seed=args.seed))
    rows: list[dict[str, float]] = []
    for _ in range(args.generations):
        batch = ga.ask()
        whole_ms, whole = timed(whole_evaluator.evaluate, batch)
        row: dict[str, float] = {'whole': whole_ms, 'prepare': 0.0}
        for k, share in enumerate(shares):
            prepare_ms, _ = timed(half_evaluator.prepare, sum(len(e) for _, e in share))
            genomes: Sequence[np.ndarray] = [batch[g] for g, _ in share]
            half_ms, result = timed(half_evaluator.evaluate_episodes, genomes, [e for _, e in share])
            for (g, _), evaluation in zip(share, result.evaluations, strict=True):
                for outcome in evaluation.episodes:  # each episode as the whole batch simulated it
                    if outcome != whole.evaluations[g].episodes[outcome.episode]:
                        raise SystemExit(f'genome {g} episode {outcome.episode}: the halves and the whole differ')
            row[f'half{k}'] = half_ms
            row['prepare'] += prepare_ms / len(shares)
        rows.append(row)
        ga.tell(np.array([e.fitness for e in whole.evaluations]))
    whole_evaluator.close()
    half_evaluator.close()
    kept = rows[2:]  # the first generations warm up
    med = {key: statistics.median(r[key] for r in kept) for key in kept[0]}
    med['sum'] = statistics.median(r['half0'] + r['half1'] for r in kept)
    med['larger'] = statistics.median(max(r['half0'], r['half1']) for r in kept)
    med['split_ceiling'] = statistics.median(r['whole'] / max(r['half0'], r['half1']) for r in kept)
    return med


def main() -> None:
    run_as_workers()
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--agents', type=int, default=2)
    parser.add_argument('--population', type=int, default=10)
    parser.add_argument('--generations', type=int, default=30)
    parser.add_argument('--rounds', type=int, default=3)
    parser.add_argument('--seed', type=int, default=11)
    args = parser.parse_args()
    rounds = []
    for r in range(args.rounds):
        m = one_round(args)
        rounds.append(m)
        print(
            f'round {r + 1}: whole {m["whole"]:.1f} ms, halves {m["half0"]:.1f} + {m["half1"]:.1f} '
            f'(sum {m["sum"]:.1f}, larger {m["larger"]:.1f}), prepare {m["prepare"]:.2f} ms; '
            f'split ceiling {m["split_ceiling"]:.3f}x',
            flush=True,
        )
    summary = {key: round(statistics.median(m[key] for m in rounds), 3) for key in rounds[0]}
    print(f'collective, {args.agents} agents, N = {args.population}, {args.generations} generations, medians:')
    print(f'  whole batch {summary["whole"]:.1f} ms; halves {summary["half0"]:.1f} and {summary["half1"]:.1f} ms')
    print(f'  halves together {summary["sum"]:.1f} ms ({summary["sum"] / summary["whole"]:.3f}x the whole)')
    print(f'  two workers can reach at most {summary["split_ceiling"]:.3f}x the in-process rate')
    write_result(
        'split_cost',
        {
            **{f'{key}_ms' if key != 'split_ceiling' else key: value for key, value in summary.items()},
            'every_round': [{key: round(value, 3) for key, value in m.items()} for m in rounds],
            'agents': args.agents,
            'population': args.population,
            'generations': args.generations,
            'rounds': args.rounds,
        },
    )


if __name__ == '__main__':
    main()
