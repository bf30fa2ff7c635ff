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
from ebts_ga.core.evaluation_archive import EvaluationArchive
from ebts_ga.run_config import RunConfig

from .batch_evaluator import BatchEvaluator
from .evaluators import make_evaluator


class SkippingFitness:
    """The evaluator as the core's ``evolve`` wants it (a batch of genomes -> fitness), with exact skipping.

    With ``skip`` a genome that agrees with an archived one on every row that
    one's evaluation used gets that fitness without being simulated (see
    ebts_ga.core.evaluation_archive), as in a distributed run.
    """

    def __init__(self, evaluator: BatchEvaluator, skip: bool = True):
        self.evaluator = evaluator
        spec = evaluator.spec
        self.archive = EvaluationArchive(spec.rows, spec.m) if skip else None
        self.generation = 0
        self.simulations = 0
        self.evaluations = 0

    def __call__(self, genomes: npt.NDArray[np.uint8]) -> npt.NDArray[np.float64]:
        """The fitness of each genome of one generation's batch."""
        fitness = np.full(len(genomes), np.nan)
        matches = [None if self.archive is None else self.archive.match(g) for g in genomes]
        simulate = [i for i, m in enumerate(matches) if m is None]
        if simulate:
            batch = self.evaluator.evaluate(genomes[simulate])
            for i, evaluation, usage in zip(simulate, batch.evaluations, batch.row_usage, strict=True):
                fitness[i] = evaluation.fitness
                if self.archive is not None:
                    self.archive.add(genomes[i], usage, self.generation, i, evaluation.fitness)
        for i, match in enumerate(matches):
            if match is not None:
                fitness[i] = match.payload
        self.generation += 1
        self.simulations += len(simulate)
        self.evaluations += len(genomes)
        return fitness


def evolve_locally(
    config: RunConfig,
    on_generation: Callable[[SimpleGA, GenerationRecord], None] | None = None,
    *,
    skip: bool = True,
) -> tuple[SimpleGA, npt.NDArray[np.int64]]:
    """Run ``config`` to its last generation; returns the GA and the best genome's row usage.

    ``skip`` as the coordinator's ``skip_evaluations``: the result is the same either way.
    """
    ga, usage, _ = evolve_counting(config, on_generation, skip=skip)
    return ga, usage


def evolve_counting(
    config: RunConfig,
    on_generation: Callable[[SimpleGA, GenerationRecord], None] | None = None,
    *,
    skip: bool = True,
) -> tuple[SimpleGA, npt.NDArray[np.int64], SkippingFitness]:
    """:func:`evolve_locally`, also returning the fitness function with its counts of simulations."""
    evaluator = make_evaluator(config.task, config.agents, config.task_params)
    try:
        fitness_fn = SkippingFitness(evaluator, skip)
        ga = evolve(fitness_fn, config.ga, config.generations, on_generation)
        best, fitness = ga.best()
        # The winner once more, for its row usage: its fitness is a pure function of the genome.
        again = evaluator.evaluate([best])
        if again.evaluations[0].fitness != fitness:
            raise RuntimeError('re-evaluation of the best genome gave a different fitness')
        return ga, again.row_usage[0], fitness_fn
    finally:
        evaluator.close()
