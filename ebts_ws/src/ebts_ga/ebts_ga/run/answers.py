"""Checking a worker's answer before it touches the GA or the record (no rclpy: fields are read by name).

Any node on the ROS domain can publish an EvaluationResult, and a broken or
foreign worker can send one that does not fit its request. Every field is
checked against the request and the run's task; an answer that does not fit
is ignored whole (:class:`MalformedAnswerError`, one line saying what is
wrong). It counts against no genome: in a run without a key anyone can send
one under any worker's id, so the request stays open for its worker (whose
honest answer may still come) until the request's timeout.

What is accepted is only a fitness that the task itself computed: status
OK, exactly the episodes the request asked for, in order, each with one
row-usage count per table row adding up to agents x frames, a fitness equal
to their sum of E1 + E2 (NaN, inf and negative values are then the task's
own "unusable") and a row usage equal to the sum of theirs. An error status
is well-formed too; the coordinator retries it.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ebts_msgs.msg import Fitness

from ..core.tasks import BEHAVIOURS
from ..core.tasks.scoring import fitness_sum
from .config import RunConfig

# every STATUS_* constant of the message, by value: OK, BAD_GENOME, UNKNOWN_RUN, UNKNOWN_TASK, FAILED
STATUS_NAMES: dict[int, str] = {
    int(getattr(Fitness, name)): name.removeprefix('STATUS_') for name in dir(Fitness) if name.startswith('STATUS_')
}


class MalformedAnswerError(ValueError):
    """An answer that does not fit its request; the message says how."""


@dataclass(frozen=True)
class AnswerShape:
    """What every OK entry of an answer must look like for a run."""

    episodes: int
    rows: int
    episode_usage: int  # row lookups per episode: agents x frames
    frames: int  # frames per episode

    @classmethod
    def of(cls, config: RunConfig) -> AnswerShape:
        """The shape of a run's answers, from its task parameters."""
        params = config.params()
        frames = params.scoring.frames
        return cls(params.episodes, config.spec.rows, config.agents * frames, frames)


def check_results(
    results: Sequence[Any], generation: int, work: Sequence[tuple[int, Sequence[int]]], shape: AnswerShape
) -> None:
    """Raise MalformedAnswerError unless ``results`` (Fitness entries) answer exactly ``work``, in order.

    ``work``: (genome index, the episodes asked for) of each genome of the request.
    """
    if len(results) != len(work):
        raise MalformedAnswerError(f'{len(results)} results for {len(work)} genomes')
    for k, (result, (index, episodes)) in enumerate(zip(results, work, strict=True)):
        where = f'result {k}'
        if int(result.generation) != generation or int(result.index) != index:
            raise MalformedAnswerError(
                f'{where} is for generation {result.generation} genome {result.index}, '
                f'the request held generation {generation} genome {index}'
            )
        if int(result.status) not in STATUS_NAMES:
            raise MalformedAnswerError(f'{where} has unknown status {result.status}')
        if int(result.status) == Fitness.STATUS_OK:
            _check_ok(result, shape, list(episodes), f'{where} (genome {index})')


def _check_ok(result: Any, shape: AnswerShape, asked: list[int], where: str) -> None:
    episodes = list(result.episodes)
    numbers = [int(e.episode) for e in episodes]
    if numbers != asked:
        raise MalformedAnswerError(f'{where} has episodes {numbers}, the request asked for {asked}')
    fitness = result.fitness
    if not isinstance(fitness, float):
        raise MalformedAnswerError(f'{where} has fitness {fitness!r}, not a float')
    summed = fitness_sum(episodes)
    if not (fitness == summed or (math.isnan(fitness) and math.isnan(summed))):
        raise MalformedAnswerError(f'{where} has fitness {fitness!r}, its episodes sum to {summed!r}')
    total = np.zeros(shape.rows, dtype=np.int64)
    for e in episodes:
        usage = np.asarray(e.row_usage, dtype=np.int64)  # a message's uint32[] is an array: no int per count
        if usage.shape != (shape.rows,):
            raise MalformedAnswerError(
                f'{where} episode {e.episode} has {len(usage)} row-usage counts, the table has {shape.rows} rows'
            )
        lookups = int(usage.sum())
        if lookups != shape.episode_usage:
            raise MalformedAnswerError(
                f'{where} episode {e.episode} counts {lookups} row lookups, an episode makes {shape.episode_usage}'
            )
        for name in BEHAVIOURS:  # frames (or agent-frames) of the episode that show it
            count, most = int(getattr(e, name)), shape.episode_usage if name == 'obstruction_frames' else shape.frames
            if count > most:
                raise MalformedAnswerError(f'{where} episode {e.episode} counts {name} {count}, more than {most}')
        total += usage
    if not np.array_equal(np.asarray(result.row_usage, dtype=np.int64), total):
        raise MalformedAnswerError(f'{where} has a row usage that is not the sum of its episodes\' row usage')


def status_name(status: int) -> str:
    """The name of a Fitness status, for messages."""
    return STATUS_NAMES.get(int(status), f'status {status}')


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, float) and isinstance(b, float):
        return struct.pack('<d', a) == struct.pack('<d', b)  # bit for bit: NaN equals NaN, 0.0 is not -0.0
    return bool(a == b)


def episode_difference(a: Any, b: Any) -> str:
    """How two well-formed evaluations of one episode differ ('' if bit-identical): the first difference."""
    for name in ('e1', 'e2', 'delivery_frame', 'final_distance', *BEHAVIOURS):
        va, vb = getattr(a, name), getattr(b, name)
        if not _same(va, vb):
            return f'episode {a.episode} {name} {va!r} against {vb!r}'
    ua, ub = list(a.row_usage), list(b.row_usage)
    if ua != ub:
        row = next(r for r, (x, y) in enumerate(zip(ua, ub, strict=True)) if x != y)
        return f'episode {a.episode} row {row} used {ua[row]} against {ub[row]} times'
    return ''
