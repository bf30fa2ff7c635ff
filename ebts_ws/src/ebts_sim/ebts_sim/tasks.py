"""The task registry: one place that maps a task name to its evaluator and GA defaults."""
from __future__ import annotations

from typing import Any

from ebts_ga.core import TASK_DEFAULTS, TASK_SPECS

from .batch import BatchTask

__all__ = ['TASK_DEFAULTS', 'available_tasks', 'make_evaluator', 'task_parameters']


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


def task_parameters(task: str, overrides: dict[str, Any] | None = None) -> dict[str, Any]:
    """Every parameter of ``task`` (defaults with ``overrides`` applied), as plain data."""
    loaded = _loader(task)
    if loaded is None:
        raise ValueError(f'unknown task {task!r}; available: {", ".join(available_tasks())}')
    return loaded[1].from_dict(overrides or {}).to_dict()
