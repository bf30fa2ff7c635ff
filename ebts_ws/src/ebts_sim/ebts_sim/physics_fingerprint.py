"""A worker's physics fingerprint for a run: whether its simulation gives the run's numbers bit for bit.

Floating-point results can differ between hosts where the code differs
(another PyBullet, numpy, numba or glibc build, another architecture; an
x86-64 host's SIMD level does not change them: docs/determinism.md). A
worker therefore evaluates fixed canary genomes under the run's task
parameters when it learns the run, and hashes every number of those
evaluations by its exact bits, together with the versions of PyBullet,
numpy, numba, Python and glibc, and how its libm was chosen
(:mod:`portable_libm`). Coordinators give work only to workers whose
fingerprint is the run's (the first one they heard).
"""

from __future__ import annotations

import dataclasses
import hashlib
import platform
import struct
from collections.abc import Callable
from importlib import metadata

import numpy as np

from .batch_evaluator import BatchEvaluator, BatchResult
from .portable_libm import libm_note

CANARY_SEED = 0x45425453  # 'EBTS': the canaries are the same on every host and for every run
CANARY_TABLES = 5  # random canaries (of 8 tried, tables 1, 3 and 4 showed a changed libm or numpy dispatch)


def canary_genomes(length: int) -> list[np.ndarray]:
    """The fixed genomes whose evaluations fingerprint the physics.

    Five random tables, which between them turn and drive the robots and
    fingertips in most ways, sense walls, robots and the object, and touch
    (a difference in the last bit of one sine shows in one or two of them,
    not in every one), and the table whose every actuator bit is 1, which
    pushes the object (most random tables never touch it, and an object left
    alone would not show its dynamics).
    """
    rng = np.random.default_rng(CANARY_SEED)
    return [rng.integers(0, 2, length, dtype=np.uint8) for _ in range(CANARY_TABLES)] + [np.ones(length, np.uint8)]


def versions() -> str:
    """The versions of what computes the physics, as the fingerprint names them."""
    pybullet, numba = (_version(name) for name in ('pybullet', 'numba'))
    python = platform.python_version()
    return f'pybullet {pybullet}, numpy {np.__version__}, numba {numba}, python {python}, {libm_note()}'


def _version(distribution: str) -> str:
    try:
        return metadata.version(distribution)
    except metadata.PackageNotFoundError:
        return 'unknown'


def batch_digest(batch: BatchResult) -> str:
    """sha256 (hex) of every number of a recorded batch by its exact bits: fitness, episodes, row usage, poses."""
    h = hashlib.sha256()
    for evaluation, usage in zip(batch.evaluations, batch.row_usage, strict=True):
        h.update(struct.pack('<d', evaluation.fitness))
        for episode in evaluation.episodes:
            for value in dataclasses.astuple(episode):
                h.update(struct.pack('<d', value) if isinstance(value, float) else repr(value).encode() + b'\0')
        h.update(np.ascontiguousarray(usage, dtype='<i8').tobytes())
    for trace in sorted(batch.traces, key=lambda t: (t.genome_index, t.episode)):
        chunks: list[bytes] = []  # one update per trace: the same bytes in the same order, without a call per value
        for frame in trace.frames:
            for name in sorted(frame):
                if frame[name] is not None:
                    chunks += (name.encode(), np.asarray(frame[name], dtype='<f8').tobytes())
        h.update(b''.join(chunks))
    return h.hexdigest()


def physics_fingerprint(evaluator: BatchEvaluator, between_frames: Callable[[], None] | None = None) -> str:
    """'<16 hex digits> (pybullet X, numpy Y, numba Z, python W, glibc V, libm)' for the evaluator's run.

    The digits hash, by their exact bits, every number of the canaries'
    evaluations and every pose of every frame of their episodes.
    ``between_frames`` is called after every frame (a worker's heartbeats).
    """
    genomes = canary_genomes(evaluator.spec.genome_length)
    episodes = [list(range(evaluator.episodes_per_evaluation))] * len(genomes)
    batch = evaluator.evaluate_episodes(genomes, episodes, record=True, between_frames=between_frames)
    return f'{batch_digest(batch)[:16]} ({versions()})'
