"""The task registry: one place that maps a task name to its evaluator and GA defaults."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ebts_ga.core import TASK_SPECS

from .batch import BatchTask


@dataclass(frozen=True)
class TaskDefaults:
    """The paper's GA settings for a task."""

    generations: int
    mutation_rate: float


TASK_DEFAULTS = {
    'collective': TaskDefaults(generations=2000, mutation_rate=0.01),   # paper: 2,000 generations, Pm 1 %
    'hand': TaskDefaults(generations=1000, mutation_rate=0.10),         # paper: 1,000 generations, Pm 10 %
}


def available_tasks() -> list[str]:
    """Names of the tasks this installation can simulate."""
    return sorted(name for name in TASK_DEFAULTS if name in TASK_SPECS and _loader(name) is not None)


def _loader(task: str):
    if task == 'collective':
        from .collective import CollectiveEvaluator, CollectiveParams
        return CollectiveEvaluator, CollectiveParams
    if task == 'hand':
        try:
            from .hand import HandEvaluator, HandParams
        except ImportError:
            return None
        return HandEvaluator, HandParams
    return None


def make_evaluator(task: str, agents: int, params: dict[str, Any] | None = None) -> BatchTask:
    """An evaluator for ``task`` with ``agents`` agents; ``params`` overrides task defaults.

    Raises ValueError naming the problem for an unknown task or bad parameters.
    """
    loaded = _loader(task)
    if loaded is None:
        raise ValueError(f'unknown task {task!r}; available: {", ".join(available_tasks())}')
    evaluator_cls, params_cls = loaded
    return evaluator_cls(agents, params_cls.from_dict(params or {}))
