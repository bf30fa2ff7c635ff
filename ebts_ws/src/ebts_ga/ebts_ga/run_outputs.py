"""What a finished (or interrupted) evolution leaves in its directory, in one place.

``best_table.json`` (loadable table file), ``best_table.md`` (readable rules
and truth table), ``fitness.png`` (fitness against generation) and
``history.csv`` (one line per generation).
"""
from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from . import __version__
from .core import BehaviorTable, GenerationRecord, TableRecord, TableSpec, readable_rules, save_table
from .core.table_io import to_markdown
from .plots import plot_fitness


def write_run_outputs(directory: Path, spec: TableSpec, genome: np.ndarray, fitness: float,
                      history: Sequence[GenerationRecord], provenance: dict[str, Any],
                      row_usage: np.ndarray | None = None, title: str = '') -> dict[str, Path]:
    """Write the best table (JSON + Markdown), the fitness plot and the history CSV."""
    directory.mkdir(parents=True, exist_ok=True)
    record = TableRecord(BehaviorTable(spec, genome), fitness,
                         {'ebts_version': __version__, **provenance}, row_usage)
    paths = {'table': save_table(directory / 'best_table.json', record)}
    markdown = directory / 'best_table.md'
    markdown.write_text(to_markdown(record, readable_rules(record.table, row_usage)))
    paths['markdown'] = markdown
    csv = directory / 'history.csv'
    lines = ['generation,best,mean,worst,std,evaluations,unusable']
    lines += [f'{r.generation},{r.best!r},{r.mean!r},{r.worst!r},{r.std!r},{r.evaluations},{r.unusable}'
              for r in history]
    csv.write_text('\n'.join(lines) + '\n')
    paths['history'] = csv
    paths['plot'] = plot_fitness(history, directory / 'fitness.png', title or f'EBTS {spec.task}')
    return paths
