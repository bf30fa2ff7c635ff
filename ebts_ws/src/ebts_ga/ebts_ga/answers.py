"""Checking a worker's answer before it touches the GA or the record (no rclpy: fields are read by name).

Any node on the ROS domain can publish an EvaluationResult, and a broken or
foreign worker can send one that does not fit its request. Every field is
checked against the request and the run's task; an answer that does not fit
is rejected whole (:class:`MalformedAnswerError`, one line saying what is
wrong) and its genomes go back to the pool.

What is accepted is only a fitness that the task itself computed: status
OK, the task's number of episodes in order, a fitness equal to their sum of
E1 + E2 (NaN, inf and negative values are then the task's own "unusable"),
and one row-usage count per table row adding up to agents x frames x
episodes. An error status is well-formed too; the coordinator retries it.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from ebts_msgs.msg import Fitness

from .run_config import RunConfig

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
    usage_total: int  # row lookups per evaluation: agents x frames x episodes

    @classmethod
    def of(cls, config: RunConfig) -> AnswerShape:
        """The shape of a run's answers, from its task parameters."""
        params = config.params()
        episodes = params.episodes
        return cls(episodes, config.spec.rows, config.agents * params.scoring.frames * episodes)


def check_results(results: Sequence[Any], generation: int, indices: Sequence[int], shape: AnswerShape) -> None:
    """Raise MalformedAnswerError unless ``results`` (Fitness entries) answer exactly these genomes, in order."""
    if len(results) != len(indices):
        raise MalformedAnswerError(f'{len(results)} results for {len(indices)} genomes')
    for k, (result, index) in enumerate(zip(results, indices, strict=True)):
        where = f'result {k}'
        if int(result.generation) != generation or int(result.index) != index:
            raise MalformedAnswerError(
                f'{where} is for generation {result.generation} genome {result.index}, '
                f'the request held generation {generation} genome {index}'
            )
        if int(result.status) not in STATUS_NAMES:
            raise MalformedAnswerError(f'{where} has unknown status {result.status}')
        if int(result.status) == Fitness.STATUS_OK:
            _check_ok(result, shape, f'{where} (genome {index})')


def _check_ok(result: Any, shape: AnswerShape, where: str) -> None:
    episodes = list(result.episodes)
    numbers = [int(e.episode) for e in episodes]
    if numbers != list(range(shape.episodes)):
        raise MalformedAnswerError(f'{where} has episodes {numbers}, the task has 0..{shape.episodes - 1}')
    fitness = result.fitness
    if not isinstance(fitness, float):
        raise MalformedAnswerError(f'{where} has fitness {fitness!r}, not a float')
    summed = sum(float(e.e1) + float(e.e2) for e in episodes)
    if not (fitness == summed or (math.isnan(fitness) and math.isnan(summed))):
        raise MalformedAnswerError(f'{where} has fitness {fitness!r}, its episodes sum to {summed!r}')
    usage = [int(u) for u in result.row_usage]
    if len(usage) != shape.rows:
        raise MalformedAnswerError(f'{where} has {len(usage)} row-usage counts, the table has {shape.rows} rows')
    if sum(usage) != shape.usage_total:
        raise MalformedAnswerError(f'{where} counts {sum(usage)} row lookups, an evaluation makes {shape.usage_total}')


def status_name(status: int) -> str:
    """The name of a Fitness status, for messages."""
    return STATUS_NAMES.get(int(status), f'status {status}')


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, float) and isinstance(b, float):
        return struct.pack('<d', a) == struct.pack('<d', b)  # bit for bit: NaN equals NaN, 0.0 is not -0.0
    return bool(a == b)


def result_difference(a: Any, b: Any) -> str:
    """How two well-formed OK evaluations of one genome differ ('' if bit-identical): the first difference."""
    if not _same(float(a.fitness), float(b.fitness)):
        return f'fitness {a.fitness!r} against {b.fitness!r}'
    for ea, eb in zip(a.episodes, b.episodes, strict=True):
        for name in ea.get_fields_and_field_types():
            va, vb = getattr(ea, name), getattr(eb, name)
            if not _same(va, vb):
                return f'episode {ea.episode} {name} {va!r} against {vb!r}'
    ua, ub = list(a.row_usage), list(b.row_usage)
    if ua != ub:
        row = next(r for r, (x, y) in enumerate(zip(ua, ub, strict=True)) if x != y)
        return f'row {row} used {ua[row]} against {ub[row]} times'
    return ''
