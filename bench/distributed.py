#!/usr/bin/env python3
"""Benchmark: evaluations per second over ROS with 1 and 2 workers, and in-process.

At paper settings (collective task, N = 10, 2 elites, uniform crossover,
Pm = 1 %), the same seed everywhere, so every configuration evaluates exactly
the same genomes. Over ROS, a real coordinator with ``workers:=1`` or
``workers:=2`` local worker processes runs on its own ROS domain (loopback
only); its rate is read from the GenerationStats it recorded (evaluations
and elapsed time from the end of generation 0 to the end of the run, so
process start-up and discovery are left out). In-process: SimpleGA and the
evaluator in this process, timed the same way.

The machine's own ceiling for two workers: two copies of the in-process loop
run at once, as two processes; their summed rate against one copy alone is
what two processes can give on this machine at all (on some of these shared
2-core machines less than 2x, on others 2x). The 2-worker ratio is also
given against it.

Every configuration simulates every genome (``skip_evaluations:=false``),
so the figures compare transport and scheduling, not skipping. Two workers
run twice per round: with shares that follow each worker's measured rate
(the default) and with equal shares (``share_by_speed:=false``), the one or
the other first in alternate rounds.

The in-process loop runs before the first configuration of a round and
after each one, and each configuration is compared with the mean of the
in-process runs just before and just after it. These shared machines change
speed by tens of per cent within minutes; a reference taken once per round
then lands in another speed than the phases it is compared with (a
"ceiling" of 2.5x, that two processes cannot give, was seen so), while the
mean of its two neighbours follows a drift that is slow against one phase.

Usage: bench/distributed.py [--generations 30] [--agents 2] [--population 10] [--rounds 3]
Each round runs the configurations one after the other and prints their
rates, the in-process runs between them, and each configuration's ratio to
its neighbours; the summary gives the median of the rounds' ratios (and
rates). The last line is one JSON object with keys evals_per_s_1_worker,
evals_per_s_2_workers, evals_per_s_2_workers_equal_shares,
evals_per_s_in_process (medians), ratio_1_worker, ratio_2_workers,
ratio_2_workers_equal_shares (medians of the per-round ratios to
in-process), ceiling_2_processes (median of the per-round ratios of two
copies at once to one), ratio_2_workers_to_ceiling, rounds and every_round
(every rate, and every in-process run in the order run); a copy goes to
bench/results/distributed.json.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import time
from collections.abc import Callable
from functools import partial
from pathlib import Path

import numpy as np

from as_workers import run_as_workers
from bench_results import write_result
from bench_runs import coordinator_argv, recorded_rate
from ebts_ga.child_processes import run_child, start_child
from ebts_ga.core import GAConfig, SimpleGA
from ebts_ga.ros.domains import reserved_domain_id
from ebts_sim.collective import CollectiveEvaluator

SEED = 11


def in_process_rate(generations: int, agents: int, population: int) -> float:
    evaluator = CollectiveEvaluator(agents)
    ga = SimpleGA(GAConfig(genome_length=128, population=population, elites=2, mutation_rate=0.01, seed=SEED))
    ga.tell(np.array([e.fitness for e in evaluator.evaluate(ga.ask()).evaluations]))
    start = time.perf_counter()
    while ga.generation + 1 < generations:
        batch = ga.ask()
        ga.tell(np.array([e.fitness for e in evaluator.evaluate(batch).evaluations]))
    elapsed = time.perf_counter() - start
    evaluator.close()
    return (ga.evaluations - population) / elapsed


def two_at_once_rate(generations: int, agents: int, population: int, out_dir: Path) -> float:
    """Summed rate of two copies of the in-process loop run at once (two processes that die with this one)."""
    argv = [sys.executable, __file__, '--child-rate', '--generations', str(generations)]
    argv += ['--agents', str(agents), '--population', str(population)]
    logs = [out_dir / f'copy{i}.json' for i in range(2)]
    children = [start_child(argv, log) for log in logs]
    for child, log in zip(children, logs, strict=True):
        if child.wait(timeout=1800) != 0:
            raise SystemExit(f'an in-process copy failed: {log.read_text()[-2000:]}')
    return sum(json.loads(log.read_text().splitlines()[-1])['rate'] for log in logs)


def ros_rate(
    workers: int, generations: int, agents: int, population: int, out_dir: Path, share_by_speed: bool = True
) -> float:
    with reserved_domain_id() as domain:
        env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
        run_id = f'bench-{workers}w-{"speed" if share_by_speed else "equal"}'
        run = argparse.Namespace(
            task='collective',
            agents=agents,
            generations=generations,
            workers=workers,
            population=population,
            seed=SEED,
            skip=False,
        )
        share = 'true' if share_by_speed else 'false'
        argv = coordinator_argv(run, output_dir=out_dir, run_id=run_id, share_by_speed=share)
        result = run_child(argv, env=env, timeout=1800)
    if result.returncode != 0:
        raise SystemExit(f'coordinator failed:\n{result.stderr[-3000:]}')
    return recorded_rate(out_dir / run_id)


def main() -> None:
    run_as_workers()
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--generations', type=int, default=30)
    parser.add_argument('--agents', type=int, default=2)
    parser.add_argument('--population', type=int, default=10, help='N (the paper: 10)')
    parser.add_argument(
        '--rounds',
        type=int,
        default=3,
        help='interleaved repetitions; medians count (shared, noisy machines)',
    )
    parser.add_argument('--child-rate', action='store_true', help=argparse.SUPPRESS)  # one in-process copy
    args = parser.parse_args()
    if args.child_rate:
        print(json.dumps({'rate': in_process_rate(args.generations, args.agents, args.population)}), flush=True)
        return
    ones, twos, equals, pairs = [], [], [], []
    ratios: dict[str, list[float]] = {'1': [], 'speed': [], 'equal': [], 'pair': []}
    references: list[list[float]] = []  # per round, every in-process run in order: before and after each phase

    def in_process() -> float:
        references[-1].append(in_process_rate(args.generations, args.agents, args.population))
        return references[-1][-1]

    def phase(key: str, measure: Callable[[], float]) -> float:
        """Run one configuration and the in-process loop after it; its ratio is to the runs either side."""
        before = references[-1][-1]
        rate = measure()
        ratios[key].append(rate / ((before + in_process()) / 2))
        return rate

    for round_no in range(args.rounds):
        references.append([])
        with tempfile.TemporaryDirectory(prefix='ebts-bench-') as tmp:
            run = (args.generations, args.agents, args.population, Path(tmp))
            in_process()
            ones.append(phase('1', partial(ros_rate, 1, *run)))
            for by_speed in (True, False) if round_no % 2 == 0 else (False, True):  # alternating order
                rate = phase('speed' if by_speed else 'equal', partial(ros_rate, 2, *run, by_speed))
                (twos if by_speed else equals).append(rate)
            pairs.append(phase('pair', partial(two_at_once_rate, *run)))
        print(
            f'round {round_no + 1}: 1 worker {ones[-1]:.2f}, 2 workers {twos[-1]:.2f} '
            f'(equal shares {equals[-1]:.2f}), two in-process copies at once {pairs[-1]:.2f}, in-process before, '
            f'between and after them {", ".join(f"{r:.2f}" for r in references[-1])} evaluations/s; ratios to '
            f'the in-process runs around each: {ratios["1"][-1]:.2f}x, {ratios["speed"][-1]:.2f}x '
            f'(equal shares {ratios["equal"][-1]:.2f}x), ceiling {ratios["pair"][-1]:.2f}x',
            flush=True,
        )
    one, two = statistics.median(ones), statistics.median(twos)
    local = statistics.median(r for runs in references for r in runs)
    ratio_1, ratio_2 = statistics.median(ratios['1']), statistics.median(ratios['speed'])
    equal, ratio_equal = statistics.median(equals), statistics.median(ratios['equal'])
    ceiling = statistics.median(ratios['pair'])
    # each against its own neighbours, so the machine's drift between the two phases cancels as far as it can
    to_ceiling = statistics.median(t / c for t, c in zip(ratios['speed'], ratios['pair'], strict=True))
    print(
        f'collective, {args.agents} agents, N = {args.population}, {args.generations} generations (seed {SEED}), '
        f'medians of {args.rounds} rounds:'
    )
    print(f'  in-process       {local:7.2f} evaluations/s')
    print(f'  ROS, 1 worker    {one:7.2f} evaluations/s  ({ratio_1:.2f}x in-process)')
    print(f'  ROS, 2 workers   {two:7.2f} evaluations/s  ({ratio_2:.2f}x in-process)')
    print(f'  ... equal shares {equal:7.2f} evaluations/s  ({ratio_equal:.2f}x in-process)')
    print(f'  two copies of in-process at once: {ceiling:.2f}x one (the machine\'s ceiling for 2 workers)')
    print(f'  2 workers against that ceiling: {to_ceiling:.2f}')
    result = {
        'evals_per_s_1_worker': round(one, 3),
        'evals_per_s_2_workers': round(two, 3),
        'evals_per_s_2_workers_equal_shares': round(equal, 3),
        'evals_per_s_in_process': round(local, 3),
        'ratio_1_worker': round(ratio_1, 3),
        'ratio_2_workers': round(ratio_2, 3),
        'ratio_2_workers_equal_shares': round(ratio_equal, 3),
        'ceiling_2_processes': round(ceiling, 3),
        'ratio_2_workers_to_ceiling': round(to_ceiling, 3),
        'rounds': args.rounds,
        'population': args.population,
        'every_round': {
            '1_worker': ones,
            '2_workers': twos,
            '2_workers_equal_shares': equals,
            'two_in_process_at_once': pairs,
            'in_process_before_between_after': references,
        },
    }
    write_result('distributed' if args.population == 10 else f'distributed_n{args.population}', result)


if __name__ == '__main__':
    main()
