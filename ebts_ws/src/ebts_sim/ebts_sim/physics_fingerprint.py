"""A worker's physics fingerprint for a run: whether its simulation gives the run's numbers bit for bit.

Floating-point results can differ between hosts (CPU features, libm, another
PyBullet or numpy build). A worker therefore evaluates a fixed canary genome
under the run's task parameters when it learns the run, and hashes every
number of that evaluation by its exact bits, together with the versions of
PyBullet, numpy and Python. Coordinators give work only to workers whose
fingerprint is the run's (the first one they heard).
"""

from __future__ import annotations

import dataclasses
import hashlib
import platform
import struct
from importlib import metadata

import numpy as np

from .batch_evaluator import BatchEvaluator

CANARY_SEED = 0x45425453  # 'EBTS': the canary genome is the same on every host and for every run


def canary_genome(length: int) -> np.ndarray:
    """The fixed genome whose evaluation fingerprints the physics."""
    return np.random.default_rng(CANARY_SEED).integers(0, 2, length, dtype=np.uint8)


def versions() -> str:
    """The versions of what computes the physics, as the fingerprint names them."""
    try:
        pybullet = metadata.version('pybullet')
    except metadata.PackageNotFoundError:
        pybullet = 'unknown'
    return f'pybullet {pybullet}, numpy {np.__version__}, python {platform.python_version()}'


def physics_fingerprint(evaluator: BatchEvaluator) -> str:
    """'<16 hex digits of the canary's hash> (pybullet X, numpy Y, python Z)' for the evaluator's run."""
    batch = evaluator.evaluate([canary_genome(evaluator.spec.genome_length)])
    evaluation = batch.evaluations[0]
    h = hashlib.sha256(struct.pack('<d', evaluation.fitness))
    for episode in evaluation.episodes:
        for value in dataclasses.astuple(episode):
            h.update(struct.pack('<d', value) if isinstance(value, float) else repr(value).encode() + b'\0')
    h.update(np.ascontiguousarray(batch.row_usage[0], dtype='<i8').tobytes())
    return f'{h.hexdigest()[:16]} ({versions()})'
