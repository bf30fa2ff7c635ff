"""The collective transport task: 2..8 mobile robots push a light-emitting object to a goal."""
from .params import CollectiveParams
from .evaluator import CollectiveEvaluator

__all__ = ['CollectiveParams', 'CollectiveEvaluator']
