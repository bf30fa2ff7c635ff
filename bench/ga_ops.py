#!/usr/bin/env python3
"""Benchmark: one simple-GA generation of EBTS against DEAP's equivalent operators.

Both do the same generation on OneMax (G = 256): roulette-wheel selection of N
parents, uniform crossover of pairs (swap p = 0.5), per-bit mutation, fitness
of the N children, next population = best N of 2 elites + children. EBTS
works on numpy arrays (SimpleGA.ask / tell), DEAP on lists (selRoulette,
cxUniform, mutFlipBit, selBest). Both are timed in this one run, so the ratio
is what to compare on a shared machine.

Usage: bench/ga_ops.py [--seconds S]. The last line of output is one JSON
object: us_per_generation, deap_us_per_generation (N = 10) and the same pair
with the suffix _n1000 (N = 1000). A copy goes to bench/results/ga_ops.json.
"""

from __future__ import annotations

import argparse
import random
import time

from deap import base, creator, tools

from bench_results import write_result
from ebts_ga.core import GAConfig, SimpleGA

G = 256
MUTATION = 0.01


def time_per_call(step, seconds: float) -> float:
    """Microseconds per call of ``step``, repeated for about ``seconds``."""
    step()  # warm up
    calls, start = 0, time.perf_counter()
    while True:
        for _ in range(10):
            step()
        calls += 10
        elapsed = time.perf_counter() - start
        if elapsed >= seconds:
            return elapsed / calls * 1e6


def ebts_step(n: int):
    ga = SimpleGA(GAConfig(genome_length=G, population=n, elites=2, mutation_rate=MUTATION, seed=1))
    ga.tell(ga.ask().sum(axis=1).astype(float))

    def step():
        batch = ga.ask()
        ga.tell(batch.sum(axis=1).astype(float))

    return step


def deap_step(n: int):
    if not hasattr(creator, 'EbtsBenchFitness'):
        creator.create('EbtsBenchFitness', base.Fitness, weights=(1.0,))
        creator.create('EbtsBenchIndividual', list, fitness=creator.EbtsBenchFitness)
    rnd = random.Random(1)
    random.seed(1)  # DEAP's operators draw from the global random module
    toolbox = base.Toolbox()
    toolbox.register('individual', tools.initRepeat, creator.EbtsBenchIndividual, lambda: rnd.randint(0, 1), G)
    population = [toolbox.individual() for _ in range(n)]
    for ind in population:
        ind.fitness.values = (sum(ind),)
    state = {'population': population}

    def step():
        pop = state['population']
        elites = tools.selBest(pop, 2)
        parents = [toolbox.clone(p) for p in tools.selRoulette(pop, n)]
        for a, b in zip(parents[0::2], parents[1::2], strict=True):
            tools.cxUniform(a, b, 0.5)
        for child in parents:
            tools.mutFlipBit(child, MUTATION)
            child.fitness.values = (sum(child),)
        state['population'] = tools.selBest(elites + parents, n)

    return step


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--seconds', type=float, default=2.0, help='time per measurement')
    args = parser.parse_args()
    result = {}
    for n, suffix in ((10, ''), (1000, '_n1000')):
        ours = time_per_call(ebts_step(n), args.seconds)
        deap = time_per_call(deap_step(n), args.seconds)
        print(
            f'N={n:5d} G={G}: EBTS {ours:10.1f} us/generation   DEAP {deap:10.1f} us/generation   '
            f'DEAP/EBTS = {deap / ours:5.1f}x'
        )
        result[f'us_per_generation{suffix}'] = round(ours, 2)
        result[f'deap_us_per_generation{suffix}'] = round(deap, 2)
    write_result('ga_ops', result)


if __name__ == '__main__':
    main()
