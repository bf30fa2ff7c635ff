"""Print a digest of every number of a set of evaluations: run in a subprocess under a given CPU dispatch.

Both tasks with 1, 2 and 4 agents: random tables, and the table whose every
actuator bit is 1 (robots drive into the object and into each other,
fingertips push it), each with its trace (every pose of every frame). One
line per task and agent count: ``<task> <agents> <sha256 of the bits>``;
then ``numba imported: <bool>`` (whether any of it imported numba).
"""

from __future__ import annotations

import sys

import numpy as np

from ebts_sim.evaluators import make_evaluator
from ebts_sim.physics_fingerprint import batch_digest

TABLES = 3  # random tables per task and agent count


def digest(task: str, agents: int) -> str:
    """sha256 of the evaluations' fitness, episodes, row usage and traces, by their exact bits."""
    evaluator = make_evaluator(task, agents)
    length = evaluator.spec.genome_length
    rng = np.random.default_rng(20261222)
    genomes = [rng.integers(0, 2, length, dtype=np.uint8) for _ in range(TABLES)] + [np.ones(length, np.uint8)]
    batch = evaluator.evaluate(genomes, record=True)
    evaluator.close()
    return batch_digest(batch)


if __name__ == '__main__':
    for task in ('collective', 'hand'):
        for agents in (1, 2, 4):
            print(task, agents, digest(task, agents), flush=True)
    print('numba imported:', 'numba' in sys.modules)
