"""Pictures of a run people would rather look at than numbers: the fitness curve."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

from .core import GenerationRecord
from .write_errors import naming


def plot_fitness(history: Sequence[GenerationRecord], path: str | os.PathLike[str], title: str) -> Path:
    """Best and mean fitness against generation, written as PNG to ``path``."""
    # matplotlib takes over a second to import: a node pays it when it draws, not when it starts
    import matplotlib

    matplotlib.use('Agg')  # files only: nodes and CI have no display
    import matplotlib.pyplot as plt

    gens = [r.generation for r in history]
    fig, ax = plt.subplots(figsize=(7, 4), dpi=110)
    ax.plot(gens, [r.best for r in history], label='best', color='tab:red', lw=1.8)
    ax.plot(gens, [r.mean for r in history], label='mean', color='tab:blue', lw=1.0, alpha=0.8)
    ax.fill_between(
        gens,
        [r.worst for r in history],
        [r.best for r in history],
        color='tab:blue',
        alpha=0.1,
        label='population range',
    )
    ax.set_xlabel('generation')
    ax.set_ylabel('fitness (sum of E1 + E2 over episodes)')
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(loc='lower right')
    fig.tight_layout()
    path = Path(path)
    with naming(path):
        fig.savefig(path)
    plt.close(fig)
    return path
