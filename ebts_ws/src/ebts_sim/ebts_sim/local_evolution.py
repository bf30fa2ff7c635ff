"""Evolution in this process, without ROS: the core's GA loop over a task's PyBullet evaluator.

``evolve`` (the command) and the tests' reference runs use :func:`evolve_locally`;
for a given :class:`~ebts_ga.run.config.RunConfig` it computes exactly what a
distributed run of that configuration computes.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import numpy.typing as npt

from ebts_ga.core import GenerationRecord, SimpleGA, evolve
from ebts_ga.core.evaluation_archive import EvaluationSkipping
from ebts_ga.core.tasks import EpisodeOutcome, total
from ebts_ga.run.config import RunConfig

from .batch_evaluator import BatchEvaluator
from .evaluators import make_evaluator


class SkippingFitness:
    """The evaluator as the core's ``evolve`` wants it (a batch of genomes -> fitness), with exact skipping.

    With ``skip`` an episode of a genome that agrees with an archived
    simulation of that episode on every row it used takes that outcome
    without being simulated (the core's EvaluationSkipping, as in a
    distributed run); only the other episodes are simulated.
    """

    def __init__(self, evaluator: BatchEvaluator, skip: bool = True):
        self.evaluator = evaluator
        spec = evaluator.spec
        self.skipping = EvaluationSkipping(evaluator.episodes_per_evaluation, spec.rows, spec.m, skip=skip)
        self.generation = 0
        self.evaluations = 0

    @property
    def simulations(self) -> int:
        """Genomes simulated on at least one episode so far."""
        return self.skipping.simulations

    @property
    def simulated_episodes(self) -> int:
        """Episodes simulated so far."""
        return self.skipping.simulated_episodes

    def __call__(self, genomes: npt.NDArray[np.uint8]) -> npt.NDArray[np.float64]:
        """The fitness of each genome of one generation's batch."""
        indices = range(len(genomes))
        plan = self.skipping.plan(genomes, indices)
        outcomes: dict[int, list[EpisodeOutcome]] = {
            i: [m.payload for m in reused.values()] for i, reused in plan.reused.items()
        }
        simulate = sorted(plan.simulate)
        if simulate:
            batch = self.evaluator.evaluate_episodes(genomes[simulate], [plan.simulate[i] for i in simulate])
            for i, evaluation, usage in zip(simulate, batch.evaluations, batch.episode_usage, strict=True):
                outcomes.setdefault(i, []).extend(evaluation.episodes)
                done = [(o.episode, u, o) for o, u in zip(evaluation.episodes, usage, strict=True)]
                self.skipping.simulated(genomes[i], self.generation, i, done)
        self.generation += 1
        self.evaluations += len(genomes)
        return np.array([total(outcomes[i]).fitness for i in indices], dtype=np.float64)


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
