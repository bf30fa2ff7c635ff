"""Conversions between EBTS core objects and ebts_msgs messages."""
from __future__ import annotations

import math

import numpy as np
from ebts_msgs.msg import BehaviorTable as BehaviorTableMsg
from ebts_msgs.msg import EpisodeResult, GenerationStats

from ..core import GenerationRecord, TableSpec


def bits_to_msg(bits: np.ndarray) -> list[int]:
    """A genome as the uint8[] field of a message."""
    return [int(b) for b in bits]


def bits_from_msg(field) -> np.ndarray:
    """A uint8[] field (array, bytes or list) as a numpy array, values unchecked."""
    return np.frombuffer(bytes(field), dtype=np.uint8) if isinstance(field, (bytes, bytearray)) \
        else np.asarray(list(field), dtype=np.int64)


def episode_msgs(episodes) -> list[EpisodeResult]:
    """Per-episode outcomes (ebts_sim.scoring.EpisodeOutcome-like) as messages."""
    out = []
    for e in episodes:
        msg = EpisodeResult()
        msg.episode = int(e.episode)
        msg.e1 = float(e.e1)
        msg.e2 = float(e.e2)
        msg.delivery_frame = -1 if e.delivery_frame is None else int(e.delivery_frame)
        msg.final_distance = float(e.final_distance)
        out.append(msg)
    return out


def stats_msg(run_id: str, record: GenerationRecord, genome_length: int, elapsed_s: float,
              evals_per_s: float, workers_alive: int) -> GenerationStats:
    """A completed generation as GenerationStats."""
    msg = GenerationStats()
    msg.run_id = run_id
    msg.generation = record.generation
    msg.best, msg.mean, msg.worst, msg.std = record.best, record.mean, record.worst, record.std
    msg.evaluations = record.evaluations
    msg.log2_search_space = float(genome_length)
    msg.elapsed_s = float(elapsed_s)
    msg.evals_per_s = float(evals_per_s)
    msg.workers_alive = workers_alive
    return msg


def table_msg(run_id: str, spec: TableSpec, genome: np.ndarray, fitness: float, generation: int,
              seed: int) -> BehaviorTableMsg:
    """A behavior table as a BehaviorTable message."""
    msg = BehaviorTableMsg()
    msg.run_id = run_id
    msg.task = spec.task
    msg.sensors = list(spec.sensors.names)
    msg.actuators = list(spec.actuators.names)
    msg.genome = bits_to_msg(genome)
    msg.fitness = float(fitness) if math.isfinite(fitness) else math.nan
    msg.generation = int(generation)
    msg.seed = int(seed)
    return msg
