"""What a finished (or interrupted) evolution leaves in its directory, in one place.

``best_table.json`` (loadable table file), ``best_table.md`` (readable rules
and truth table), ``fitness.png`` (fitness against generation) and
``history.csv`` (one line per generation). The coordinator and ``evolve``
write them the same way, with the same provenance.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from .. import __version__
from ..core import BehaviorTable, SimpleGA, TableRecord, readable_rules, save_table
from ..core.table_io import to_markdown
from ..plots import plot_fitness
from ..write_errors import naming
from .config import RunConfig


def provenance(config: RunConfig, ga: SimpleGA, **extra: Any) -> dict[str, Any]:
    """Where a best table comes from: run, generation, seed, agents, GA settings, search space."""
    return {
        'run_id': config.run_id,
        'generation': ga.generation,
        'seed': config.ga.seed,
        'agents': config.agents,
        'ga': config.ga.to_dict(),
        'search_space': ga.search_space().describe(),
        **extra,
    }


def write_run_outputs(
    directory: Path,
    config: RunConfig,
    ga: SimpleGA,
    row_usage: npt.ArrayLike | None = None,
    title: str = '',
    **extra: Any,
) -> dict[str, Path]:
    """Write the GA's best table (JSON + Markdown), the fitness plot and the history CSV."""
    directory.mkdir(parents=True, exist_ok=True)
    genome, fitness = ga.best()
    usage = None if row_usage is None else np.asarray(row_usage)
    record = TableRecord(
        BehaviorTable(config.spec, genome),
        fitness,
        {'ebts_version': __version__, **provenance(config, ga, **extra)},
        usage,
        config.params().readings(),
    )
    paths = {'table': save_table(directory / 'best_table.json', record)}
    markdown = directory / 'best_table.md'
    with naming(markdown):
        markdown.write_text(to_markdown(record, readable_rules(record.table, usage)))
    paths['markdown'] = markdown
    csv = directory / 'history.csv'
    lines = ['generation,best,mean,worst,std,evaluations,unusable']
    lines += [
        f'{r.generation},{r.best!r},{r.mean!r},{r.worst!r},{r.std!r},{r.evaluations},{r.unusable}' for r in ga.history
    ]
    with naming(csv):
        csv.write_text('\n'.join(lines) + '\n')
    paths['history'] = csv
    paths['plot'] = plot_fitness(ga.history, directory / 'fitness.png', title or config.title)
    return paths
