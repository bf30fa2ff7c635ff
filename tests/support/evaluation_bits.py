"""Print a digest of every number of a set of evaluations: run in a subprocess under a given CPU dispatch.

Both tasks with 1, 2 and 4 agents: random tables, and the table whose every
actuator bit is 1 (robots drive into the object and into each other,
fingertips push it), each with its trace (every pose of every frame). One
line per task and agent count: ``<task> <agents> <sha256 of the bits>``.
"""

from __future__ import annotations

import dataclasses
import hashlib
import struct

import numpy as np

from ebts_sim.evaluators import make_evaluator

TABLES = 3  # random tables per task and agent count


def digest(task: str, agents: int) -> str:
    """sha256 of the evaluations' fitness, episodes, row usage and traces, by their exact bits."""
    evaluator = make_evaluator(task, agents)
    length = evaluator.spec.genome_length
    rng = np.random.default_rng(20261222)
    genomes = [rng.integers(0, 2, length, dtype=np.uint8) for _ in range(TABLES)] + [np.ones(length, np.uint8)]
    batch = evaluator.evaluate(genomes, record=True)
    h = hashlib.sha256()
    for evaluation, usage in zip(batch.evaluations, batch.row_usage, strict=True):
        h.update(struct.pack('<d', evaluation.fitness))
        for episode in evaluation.episodes:
            h.update(repr(dataclasses.astuple(episode)).encode())
        h.update(np.ascontiguousarray(usage, dtype='<i8').tobytes())
    for trace in batch.traces:
        for frame in trace.frames:
            for name in sorted(frame):
                if frame[name] is not None:
                    h.update(name.encode() + np.ascontiguousarray(frame[name], dtype='<f8').tobytes())
    evaluator.close()
    return h.hexdigest()


if __name__ == '__main__':
    for task in ('collective', 'hand'):
        for agents in (1, 2, 4):
            print(task, agents, digest(task, agents), flush=True)
