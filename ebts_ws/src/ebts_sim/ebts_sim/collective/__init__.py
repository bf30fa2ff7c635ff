"""The collective transport task in PyBullet (its definition and parameters: ebts_ga.core.tasks.collective)."""

from .evaluator import CollectiveEvaluator

__all__ = ["CollectiveEvaluator"]
