"""``ros2 run ebts_sim evolve``: a quick local evolution, in-process, without ROS.

Runs the simple GA on a task with the batched PyBullet evaluator, shows a
progress bar (generation, best and mean fitness, evaluations per second) and
writes into ``--output-dir``: ``best_table.json`` (a table file),
``best_table.md`` (readable rules), ``fitness.png`` and ``history.csv``.
The last line printed is the output directory. Bad settings (an unknown
task, agents the task does not allow, a bad ``--task-params``) give one line
and exit status 2 before any physics world is built.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from ebts_ga.cli import HelpFormatter, fail, positive_int, probability, progress_bar
from ebts_ga.core import TASKS, GenerationRecord, SimpleGA
from ebts_ga.core.operators import CROSSOVERS
from ebts_ga.run.config import RunConfig, SettingsError, resolve_run_config
from ebts_ga.run.outputs import write_run_outputs
from ebts_ga.write_errors import describe_os_error

from ..local_evolution import evolve_locally


def build_parser() -> argparse.ArgumentParser:
    """Argument parser of the evolve tool."""
    parser = argparse.ArgumentParser(
        formatter_class=HelpFormatter, prog='evolve', description='Evolve a behavior table in-process (no ROS).'
    )
    parser.add_argument('--task', default='collective', choices=sorted(TASKS), help='the task to evolve for')
    parser.add_argument('--agents', type=positive_int, default=2, help='robots or fingertips')
    parser.add_argument(
        '--generations',
        type=positive_int,
        help="generations incl. the initial one (default: the task's paper value, 2000 collective / 1000 hand)",
    )
    parser.add_argument('--population', type=positive_int, default=10, help='tables per generation')
    parser.add_argument('--elites', type=int, default=2, help='best tables kept unchanged each generation')
    parser.add_argument('--crossover', default='uniform', choices=CROSSOVERS, help='crossover operator')
    parser.add_argument('--crossover-rate', type=probability, default=1.0, help='share of children made by crossover')
    parser.add_argument('--mutation-rate', type=probability, help="per-bit mutation (default: the task's paper value)")
    parser.add_argument('--seed', type=int, default=0, help='fixes the run')
    parser.add_argument('--task-params', default='', help='JSON object overriding task parameters (default: none)')
    parser.add_argument('--output-dir', default='runs/local', help='where the table, plot and history go')
    parser.add_argument('--no-progress', action='store_true', help='no progress bar (log lines instead)')
    parser.add_argument('--no-skip', action='store_true', help='simulate every child (no evaluation skipping)')
    return parser


def config_from_args(args: argparse.Namespace) -> RunConfig:
    """The run the arguments describe (SettingsError on a bad one)."""
    return resolve_run_config(
        task=args.task,
        agents=args.agents,
        generations=args.generations or 0,
        population=args.population,
        elites=args.elites,
        crossover=args.crossover,
        crossover_rate=args.crossover_rate,
        mutation_rate=args.mutation_rate,
        seed=args.seed,
        task_params=args.task_params,
        run_id=f'local-{args.task}-{args.agents}-seed{args.seed}',
    )


def run(config: RunConfig, output_dir: Path, show_progress: bool, skip: bool = True) -> Path:
    """Evolve (``skip``: with evaluation skipping) and write the outputs; returns the output directory."""
    output_dir.mkdir(parents=True, exist_ok=True)
    bar = progress_bar(config.generations, f'{config.task} x{config.agents}', 'gen', shown=show_progress)
    started = last = time.perf_counter()

    def on_generation(ga: SimpleGA, record: GenerationRecord) -> None:
        nonlocal last
        now = time.perf_counter()
        rate_now = config.ga.population / max(now - last, 1e-9)
        last = now
        bar.set_postfix(best=f'{record.best:.1f}', mean=f'{record.mean:.1f}', evals_s=f'{rate_now:.0f}')
        bar.update(1)
        if not show_progress and (record.generation % 10 == 0 or record.generation + 1 == config.generations):
            print(
                f'generation {record.generation}: best {record.best:.2f} mean {record.mean:.2f} '
                f'({rate_now:.0f} evaluations/s)',
                file=sys.stderr,
            )

    try:
        ga, usage = evolve_locally(config, on_generation, skip=skip)
    finally:
        bar.close()
    write_run_outputs(
        output_dir,
        config,
        ga,
        usage,
        title=f'EBTS {config.task}, {config.agents} agents, seed {config.ga.seed}',
        wall_seconds=round(time.perf_counter() - started, 1),
    )
    return output_dir


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``ros2 run ebts_sim evolve``."""
    args = build_parser().parse_args(argv)
    try:
        config = config_from_args(args)
    except SettingsError as exc:
        return fail('evolve', exc, 2)
    try:
        out = run(config, Path(args.output_dir), not args.no_progress, skip=not args.no_skip)
    except OSError as exc:
        return fail('evolve', describe_os_error(exc), 1)
    except (ValueError, RuntimeError) as exc:
        return fail('evolve', exc, 1)
    except KeyboardInterrupt:
        return 130
    print(out.resolve())
    return 0


if __name__ == '__main__':
    sys.exit(main())
