"""The multi-fingered hand task: planar two-link fingers transfer an object to the central goal."""
from .params import HandParams
from .evaluator import HandEvaluator

__all__ = ['HandParams', 'HandEvaluator']
