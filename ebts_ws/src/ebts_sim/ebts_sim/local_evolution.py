"""Evolution in this process, without ROS: the core's GA loop over a task's PyBullet evaluator.

``evolve`` (the command) and the tests' reference runs use :func:`evolve_locally`;
for a given :class:`~ebts_ga.run_config.RunConfig` it computes exactly what a
distributed run of that configuration computes.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import numpy.typing as npt

from ebts_ga.core import GenerationRecord, SimpleGA, evolve
from ebts_ga.run_config import RunConfig

from .batch_evaluator import BatchEvaluator
from .evaluators import make_evaluator


def fitness_function(evaluator: BatchEvaluator) -> Callable[[npt.NDArray[np.uint8]], npt.NDArray[np.float64]]:
    """The evaluator as the core's ``evolve`` wants it: a batch of genomes -> their fitness."""

    def fitness(genomes: npt.NDArray[np.uint8]) -> npt.NDArray[np.float64]:
        return np.array([e.fitness for e in evaluator.evaluate(genomes).evaluations])

    return fitness


def evolve_locally(
    config: RunConfig, on_generation: Callable[[SimpleGA, GenerationRecord], None] | None = None
) -> tuple[SimpleGA, npt.NDArray[np.int64]]:
    """Run ``config`` to its last generation; returns the GA and the best genome's row usage."""
    evaluator = make_evaluator(config.task, config.agents, config.task_params)
    try:
        ga = evolve(fitness_function(evaluator), config.ga, config.generations, on_generation)
        best, fitness = ga.best()
        # The winner once more, for its row usage: its fitness is a pure function of the genome.
        again = evaluator.evaluate([best])
        if again.evaluations[0].fitness != fitness:
            raise RuntimeError('re-evaluation of the best genome gave a different fitness')
        return ga, again.row_usage[0]
    finally:
        evaluator.close()
