"""``ros2 run ebts_sim evolve``: a quick local evolution, in-process, without ROS.

Runs the simple GA on a task with the batched PyBullet evaluator, shows a
progress bar (generation, best and mean fitness, evaluations per second) and
writes into ``--output-dir``: ``best_table.json`` (a table file),
``best_table.md`` (readable rules), ``fitness.png`` and ``history.csv``.
The last line printed is the output directory.
"""
from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from tqdm import tqdm

from ebts_ga.core import GAConfig, SimpleGA
from ebts_ga.core.operators import CROSSOVERS
from ebts_ga.run_outputs import write_run_outputs

from .cli_common import fail, positive_int, rate
from .tasks import TASK_DEFAULTS, make_evaluator


def build_parser() -> argparse.ArgumentParser:
    """Argument parser of the evolve tool."""
    parser = argparse.ArgumentParser(prog='evolve', description='Evolve a behavior table in-process (no ROS).')
    parser.add_argument('--task', default='collective', choices=sorted(TASK_DEFAULTS))
    parser.add_argument('--agents', type=positive_int, default=2)
    parser.add_argument('--generations', type=positive_int, help="generations incl. the initial one "
                        "(default: the task's paper value, 2000 collective / 1000 hand)")
    parser.add_argument('--population', type=positive_int, default=10)
    parser.add_argument('--elites', type=int, default=2)
    parser.add_argument('--crossover', default='uniform', choices=CROSSOVERS)
    parser.add_argument('--crossover-rate', type=rate, default=1.0)
    parser.add_argument('--mutation-rate', type=rate, help="per-bit mutation (default: the task's paper value)")
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--output-dir', default='runs/local')
    parser.add_argument('--no-progress', action='store_true', help='no progress bar (log lines instead)')
    return parser


def run(args: argparse.Namespace) -> Path:
    """Evolve and write the outputs; returns the output directory."""
    defaults = TASK_DEFAULTS[args.task]
    generations = args.generations or defaults.generations
    evaluator = make_evaluator(args.task, args.agents)
    config = GAConfig(genome_length=evaluator.spec.genome_length, population=args.population,
                      elites=args.elites, crossover=args.crossover, crossover_rate=args.crossover_rate,
                      mutation_rate=defaults.mutation_rate if args.mutation_rate is None else args.mutation_rate,
                      seed=args.seed)
    ga = SimpleGA(config)
    out = Path(args.output_dir)
    out.mkdir(parents=True, exist_ok=True)
    bar = tqdm(total=generations, desc=f'{args.task} x{args.agents}', unit='gen', file=sys.stderr,
               disable=args.no_progress, dynamic_ncols=True)
    started = time.perf_counter()
    try:
        while ga.generation + 1 < generations:
            t0 = time.perf_counter()
            batch = ga.ask()
            result = evaluator.evaluate(batch)
            record = ga.tell(np.array([e.fitness for e in result.evaluations]))
            rate_now = len(batch) / max(time.perf_counter() - t0, 1e-9)
            bar.set_postfix(best=f'{record.best:.1f}', mean=f'{record.mean:.1f}', evals_s=f'{rate_now:.0f}')
            bar.update(1)
            if args.no_progress and (record.generation % 10 == 0 or record.generation + 1 == generations):
                print(f'generation {record.generation}: best {record.best:.2f} mean {record.mean:.2f} '
                      f'({rate_now:.0f} evaluations/s)', file=sys.stderr)
    finally:
        bar.close()
    best, fitness = ga.best()
    # Evaluate the winner once more for its row usage; the fitness is a pure function of it.
    again = evaluator.evaluate([best])
    if again.evaluations[0].fitness != fitness:
        raise RuntimeError('re-evaluation of the best genome gave a different fitness')
    write_run_outputs(out, evaluator.spec, best, fitness, ga.history,
                      {'run_id': f'local-{args.task}-{args.agents}-seed{args.seed}', 'generation': ga.generation,
                       'seed': args.seed, 'agents': args.agents, 'ga': config.to_dict(),
                       'search_space': ga.search_space().describe(),
                       'wall_seconds': round(time.perf_counter() - started, 1)},
                      again.row_usage[0], title=f'EBTS {args.task}, {args.agents} agents, seed {args.seed}')
    evaluator.close()
    return out


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``ros2 run ebts_sim evolve``."""
    args = build_parser().parse_args(argv)
    try:
        out = run(args)
    except ValueError as exc:
        return fail('evolve', exc)
    except KeyboardInterrupt:
        return 130
    print(out.resolve())
    return 0


if __name__ == '__main__':
    sys.exit(main())
