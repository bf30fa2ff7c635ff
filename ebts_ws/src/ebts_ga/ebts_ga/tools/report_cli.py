"""``ros2 run ebts_ga report CAMPAIGN_DIR [--output-dir D]``: the paper's figures and tables from a campaign's bags.

Reads every run under ``CAMPAIGN_DIR/runs/`` (or every run directory right
under ``CAMPAIGN_DIR``) from its bag alone and writes ``report.md`` with its
PNGs (ebts_ga.campaign.report). Runs that are not finished are listed and
left out; a bag that cannot be read is named on one line and left out.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from ..campaign.plan import CampaignError, read_plan
from ..campaign.report import markdown, replay_strips, run_readings, write_figures
from ..campaign.results import ResultsError, RunResults, group_by_condition, run_results
from ..cli import HelpFormatter, fail

PROG = 'report'


def parser() -> argparse.ArgumentParser:
    """The command line of ``report``."""
    p = argparse.ArgumentParser(
        formatter_class=HelpFormatter, prog=PROG, description="A campaign's report (markdown and PNGs) from its bags."
    )
    p.add_argument('campaign', type=Path, help='campaign directory (or a directory of run directories)')
    p.add_argument('--output-dir', type=Path, help='where the report goes (default CAMPAIGN/report)')
    p.add_argument('--markdown', type=Path, help='where the markdown goes (default OUTPUT_DIR/report.md)')
    p.add_argument('--title', default='', help='the markdown\'s title (default: the campaign\'s name)')
    p.add_argument('--no-strips', action='store_true', help='no re-simulated pictures of the best tables')
    return p


def run_directories(campaign: Path) -> list[Path]:
    """The run directories of a campaign (``runs/*``) or of a folder of runs, by name."""
    root = campaign / 'runs' if (campaign / 'runs').is_dir() else campaign
    return sorted(d for d in root.iterdir() if d.is_dir() and (d / 'metadata.yaml').exists() or d.suffix == '.mcap')


def make_report(args: argparse.Namespace) -> Path:
    """Read the runs, write figures, strips and markdown; returns the markdown's path."""
    if not args.campaign.is_dir():
        raise ResultsError(f'{args.campaign} is not a directory')
    directories = run_directories(args.campaign)
    runs: list[RunResults] = []
    where: dict[str, Path] = {}
    unfinished = []
    for d in directories:
        try:
            r = run_results(d)
        except ResultsError as exc:
            print(f'{PROG}: warning: {exc}; left out', file=sys.stderr)
            continue
        if not r.finished:
            unfinished.append(f'{d.name} ({len(r.best_curve)} of {r.planned_generations} generations)')
            continue
        runs.append(r)
        where[r.name] = d
    if not runs:
        raise ResultsError(f'{args.campaign}: no finished run to report ({len(directories)} run directories)')
    out = args.output_dir or args.campaign / 'report'
    out.mkdir(parents=True, exist_ok=True)
    conditions = group_by_condition(runs)
    figures = write_figures(conditions, out)
    strips = [] if args.no_strips else replay_strips(conditions, lambda r: where[r.name], out)
    readings = run_readings(conditions)
    title = args.title or f'EBTS campaign {args.campaign.resolve().name}'
    path = args.markdown or out / 'report.md'
    path.parent.mkdir(parents=True, exist_ok=True)
    intro = _plan_lines(args.campaign, len(runs), len(directories))
    path.write_text(markdown(title, conditions, figures, strips, unfinished, readings, path.parent, intro))
    return path


def _plan_lines(campaign: Path, finished: int, found: int) -> list[str]:
    """What the campaign planned (its campaign.json, when it has one) and how much of it the report covers."""
    try:
        plan = read_plan(campaign)
    except CampaignError:
        plan = None
    if plan is None:
        return [f'{finished} finished runs of {found} run directories.', '']
    conditions, seeds = ', '.join(map(str, plan.conditions)), plan.seeds
    generations = plan.generations or "each task's paper value"
    shared = ', '.join(f'{k}={v}' for k, v in plan.parameters.items()) or 'none'
    variants = ''.join(f'; variant {k} = {v}' for k, v in plan.variants.items())
    planned = len(plan.conditions) * len(seeds)
    return [
        f'Campaign plan: conditions {conditions}; seeds {", ".join(map(str, seeds))}; generations {generations}; '
        f'shared parameters {shared}{variants}. This report covers the {finished} finished runs of the {planned} '
        'planned.',
        '',
    ]


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; 0 when written, 1 when there is nothing to report or it cannot be written."""
    args = parser().parse_args(argv)
    try:
        print(make_report(args))
    except (ResultsError, OSError) as exc:
        return fail(PROG, exc, 1)
    return 0


if __name__ == '__main__':
    sys.exit(main())
