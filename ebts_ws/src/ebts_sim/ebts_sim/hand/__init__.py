"""The multi-fingered hand task in PyBullet (its definition, parameters and kinematics: ebts_ga.core.tasks.hand)."""

from .evaluator import HandEvaluator

__all__ = ["HandEvaluator"]
