"""Which evaluator simulates which task: the one place that maps a task name to its PyBullet evaluator."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from ebts_ga.core import get_task

from .batch_evaluator import BatchEvaluator


def _collective() -> type[BatchEvaluator]:
    from .collective import CollectiveEvaluator

    return CollectiveEvaluator


def _hand() -> type[BatchEvaluator]:
    from .hand import HandEvaluator

    return HandEvaluator


EVALUATORS: dict[str, Callable[[], type[BatchEvaluator]]] = {'collective': _collective, 'hand': _hand}


def available_tasks() -> list[str]:
    """Names of the tasks this installation can simulate."""
    return sorted(EVALUATORS)


def make_evaluator(task: str, agents: int, params: Mapping[str, Any] | None = None) -> BatchEvaluator:
    """An evaluator for ``task`` with ``agents`` agents; ``params`` overrides the task's defaults.

    Raises ValueError naming the problem (unknown task, bad parameters, agents out of range).
    """
    definition = get_task(task)
    if task not in EVALUATORS:
        raise ValueError(f'this installation cannot simulate task {task!r}')
    evaluator_type = EVALUATORS[task]()
    return evaluator_type(agents, definition.checked_params(agents, params))  # type: ignore[call-arg]
