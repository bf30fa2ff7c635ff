"""Every ebts_msgs message EBTS sends is built here, from core objects and plain values.

Nodes call these builders instead of filling messages field by field, so a
message's meaning (what each field holds, NaN for an unknown fitness, -1 for
"not delivered") is written down once.
"""

from __future__ import annotations

import array
import copy
import json
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt
from builtin_interfaces.msg import Time
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock

from ebts_msgs.msg import (
    AgentStep,
    EpisodeResult,
    EvaluationRequest,
    EvaluationResult,
    Fitness,
    GenerationStats,
    Genome,
    Individual,
    RunInfo,
    WorkerEvent,
    WorkerStatus,
    WorldEpisode,
)
from ebts_msgs.msg import BehaviorTable as BehaviorTableMsg

from ..core import GenerationRecord, TableSpec
from ..core.tasks import BEHAVIOURS, EpisodeOutcome
from ..core.tasks.scoring import fitness_sum
from ..run.config import RunConfig


def bits_to_msg(bits: npt.ArrayLike) -> array.array[int]:
    """A genome as the uint8[] field of a message (raises ValueError for a value outside 0..255)."""
    return array.array('B', _exact(bits, np.uint8).tobytes())  # from the buffer: no Python int per bit


def counts_to_msg(counts: npt.ArrayLike) -> array.array[int]:
    """Counts (row usage) as a uint32[] field of a message (raises ValueError outside 0..2**32 - 1)."""
    return array.array('I', _exact(counts, np.uint32).tobytes())


def _exact(values: npt.ArrayLike, dtype: type[np.unsignedinteger[Any]]) -> npt.NDArray[Any]:
    given = np.asarray(values)
    out = given.astype(dtype)
    if not np.array_equal(out, given):
        raise ValueError(f'values outside the range of {np.dtype(dtype).name}')
    return out


def bits_from_msg(field: Any) -> npt.NDArray[np.int64] | npt.NDArray[np.uint8]:
    """A uint8[] field (array, bytes or list) as a numpy array, values unchecked."""
    if isinstance(field, (bytes, bytearray)) or (isinstance(field, array.array) and field.typecode == 'B'):
        return np.frombuffer(field, dtype=np.uint8)
    return np.asarray(list(field), dtype=np.int64)


def summed_row_usage(episodes: Sequence[EpisodeResult]) -> npt.NDArray[np.int64]:
    """The row usage of an evaluation: the sum of its episodes' (each as long as the table's rows)."""
    return np.sum([np.asarray(e.row_usage, dtype=np.int64) for e in episodes], axis=0, dtype=np.int64)


# -- coordinator -> everyone ---------------------------------------------------------------
def run_info_msg(config: RunConfig, stamp: Time) -> RunInfo:
    """The latched description of a run: what a worker needs to reproduce its evaluations."""
    msg = RunInfo()
    msg.stamp = stamp
    msg.run_id = config.run_id
    msg.task = config.task
    msg.agents = config.agents
    msg.genome_length = config.spec.genome_length
    msg.task_params_json = json.dumps(config.task_params, sort_keys=True)
    msg.ga_params_json = json.dumps({**config.ga.to_dict(), 'generations': config.generations}, sort_keys=True)
    msg.ebts_version = config.ebts_version
    return msg


def request_msg(
    run_id: str,
    worker_id: str,
    request_id: int,
    generation: int,
    work: Sequence[tuple[int, Sequence[int]]],
    batch: npt.NDArray[np.uint8],
) -> EvaluationRequest:
    """A request for one worker: (genome index, its episodes to simulate) of ``generation`` (rows of ``batch``)."""
    request = EvaluationRequest()
    request.run_id = run_id
    request.worker_id = worker_id
    request.request_id = request_id
    for index, episodes in work:
        genome = Genome()
        genome.run_id = run_id
        genome.generation = generation
        genome.index = index
        genome.bits = bits_to_msg(batch[index])
        genome.episodes = [int(e) for e in episodes]
        request.genomes.append(genome)
    return request


def worker_event_msg(run_id: str, worker_id: str, kind: int, detail: str, stamp: Time) -> WorkerEvent:
    """Something that happened to a worker (one of WorkerEvent's constants)."""
    msg = WorkerEvent()
    msg.stamp = stamp
    msg.run_id = run_id
    msg.worker_id = worker_id
    msg.event = kind
    msg.detail = detail
    return msg


def individual_msg(
    run_id: str, generation: int, index: int, bits: npt.ArrayLike, episodes: Sequence[EpisodeResult], worker_ids: str
) -> Individual:
    """An evaluated genome as recorded, from its episodes in order (simulated or reused).

    Its fitness is their sum of E1 + E2 and its row usage the sum of theirs:
    what one worker simulating every episode reports, to the bit.
    """
    individual = Individual()
    individual.run_id = run_id
    individual.generation = generation
    individual.index = index
    individual.bits = bits_to_msg(bits)
    individual.fitness = fitness_sum(episodes)
    individual.episodes = list(episodes)
    individual.row_usage = counts_to_msg(summed_row_usage(episodes))
    individual.worker_id = worker_ids
    if all(e.reused for e in episodes):
        individual.reused = True
        individual.reused_generation = episodes[0].reused_generation
        individual.reused_index = episodes[0].reused_index
    return individual


def reused_episode_msg(simulated: EpisodeResult, generation: int, index: int) -> EpisodeResult:
    """An episode not simulated: the outcome of ``simulated`` (episode of genome ``index`` of ``generation``)."""
    episode = copy.deepcopy(simulated)
    episode.reused = True
    episode.reused_generation = generation
    episode.reused_index = index
    return episode


def stats_msg(
    run_id: str,
    record: GenerationRecord,
    genome_length: int,
    elapsed_s: float,
    evals_per_s: float,
    workers_alive: int,
    simulations: int,
    simulated_episodes: int,
) -> GenerationStats:
    """A completed generation as GenerationStats (so far: evaluations simulated at all, episodes simulated)."""
    msg = GenerationStats()
    msg.run_id = run_id
    msg.generation = record.generation
    msg.best, msg.mean, msg.worst, msg.std = record.best, record.mean, record.worst, record.std
    msg.evaluations = record.evaluations
    msg.simulations = simulations
    msg.simulated_episodes = simulated_episodes
    msg.log2_search_space = float(genome_length)
    msg.elapsed_s = float(elapsed_s)
    msg.evals_per_s = float(evals_per_s)
    msg.workers_alive = workers_alive
    return msg


def table_msg(
    run_id: str,
    spec: TableSpec,
    genome: npt.ArrayLike,
    fitness: float,
    generation: int,
    seed: int,
    readings: Mapping[str, Any] | None = None,
) -> BehaviorTableMsg:
    """A behavior table as a BehaviorTable message (``readings``: the model's it was evolved under)."""
    msg = BehaviorTableMsg()
    msg.run_id = run_id
    msg.task = spec.task
    msg.sensors = list(spec.sensors.names)
    msg.actuators = list(spec.actuators.names)
    msg.genome = bits_to_msg(genome)
    msg.fitness = float(fitness) if math.isfinite(fitness) else math.nan
    msg.generation = int(generation)
    msg.seed = int(seed)
    msg.readings_json = '' if readings is None else json.dumps(dict(readings), sort_keys=True)
    return msg


# -- worker -> coordinator ------------------------------------------------------------------
def episode_msgs(
    episodes: Sequence[EpisodeOutcome], row_usage: Sequence[npt.ArrayLike] | npt.NDArray[np.int64] | None = None
) -> list[EpisodeResult]:
    """Per-episode outcomes as messages, each with the row usage of its episode (if given)."""
    out = []
    usages = row_usage if row_usage is not None else [()] * len(episodes)
    for e, usage in zip(episodes, usages, strict=True):
        msg = EpisodeResult()
        msg.episode = int(e.episode)
        msg.e1 = float(e.e1)
        msg.e2 = float(e.e2)
        msg.delivery_frame = -1 if e.delivery_frame is None else int(e.delivery_frame)
        msg.final_distance = float(e.final_distance)
        msg.row_usage = counts_to_msg(usage)
        for name in BEHAVIOURS:
            setattr(msg, name, int(getattr(e.behaviour, name)))
        out.append(msg)
    return out


def unanswered_fitness_msg(run_id: str, genome: Genome) -> Fitness:
    """The Fitness entry for a genome of a request before it is evaluated: NaN, to be filled in or flagged."""
    msg = Fitness()
    msg.run_id = run_id
    msg.generation = genome.generation
    msg.index = genome.index
    msg.fitness = math.nan
    return msg


def result_msg(
    request: EvaluationRequest, worker_id: str, results: list[Fitness], eval_seconds: float
) -> EvaluationResult:
    """A worker's answer to one request."""
    answer = EvaluationResult()
    answer.run_id = request.run_id
    answer.worker_id = worker_id
    answer.request_id = request.request_id
    answer.results = results
    answer.eval_seconds = eval_seconds
    return answer


def failed_result_msg(request: EvaluationRequest, worker_id: str, error: str) -> EvaluationResult:
    """The answer to a request that could not be handled: STATUS_FAILED with ``error`` for each genome."""
    results = []
    for genome in request.genomes:
        f = unanswered_fitness_msg(request.run_id, genome)
        f.status, f.error = Fitness.STATUS_FAILED, error
        results.append(f)
    return result_msg(request, worker_id, results, 0.0)


def worker_status_msg(
    *,
    stamp: Time,
    worker_id: str,
    hostname: str,
    pid: int,
    tasks: Sequence[str],
    runs: Sequence[str],
    fingerprints: Sequence[str] = (),
    state: int,
    queued: int,
    evaluated: int,
) -> WorkerStatus:
    """A worker's heartbeat."""
    msg = WorkerStatus()
    msg.stamp = stamp
    msg.worker_id = worker_id
    msg.hostname = hostname
    msg.pid = pid
    msg.tasks = list(tasks)
    msg.runs = list(runs)
    msg.fingerprints = list(fingerprints)
    msg.state = state
    msg.queued = queued
    msg.evaluated = evaluated
    return msg


# -- live world -----------------------------------------------------------------------------
def time_msg(seconds: float) -> Time:
    """A sim-time stamp: whole seconds and nanoseconds (rounded to the nearest)."""
    total = round(seconds * 1e9)
    return Time(sec=total // 1_000_000_000, nanosec=total % 1_000_000_000)


def clock_msg(stamp: Time) -> Clock:
    """The /clock message of a sim-time stamp."""
    msg = Clock()
    msg.clock = stamp
    return msg


def yaw_quaternion(yaw: float) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a rotation by ``yaw`` about z."""
    return (0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0))


def odometry_msg(stamp: Time, child_frame: str, x_m: float, y_m: float, yaw: float) -> Odometry:
    """A ground-truth pose in the world frame."""
    msg = Odometry()
    msg.header.stamp = stamp
    msg.header.frame_id = 'world'
    msg.child_frame_id = child_frame
    msg.pose.pose.position.x, msg.pose.pose.position.y = float(x_m), float(y_m)
    q = msg.pose.pose.orientation
    q.x, q.y, q.z, q.w = yaw_quaternion(float(yaw))
    return msg


def world_episode_msg(
    stamp: Time, task: str, agents: int, outcome: EpisodeOutcome, frames: int, stale: int, inexact: int
) -> WorldEpisode:
    """An episode a live world has finished."""
    msg = WorldEpisode()
    msg.header.stamp = stamp
    msg.header.frame_id = 'world'
    msg.task = task
    msg.agents = agents
    msg.result = episode_msgs([outcome])[0]
    msg.frames = frames
    msg.stale_frames = stale
    msg.inexact_commands = inexact
    return msg


def agent_step_msg(
    stamp: Time,
    frame_id: str,
    agent: str,
    spec: TableSpec,
    bits: Sequence[int] | None,
    row: int,
    actuators: Any,
    stopped: bool,
) -> AgentStep:
    """One step of an agent: the sensor bits it read (none when it stopped), the row and the actuator bits."""
    msg = AgentStep()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.agent = agent
    msg.sensor_names = list(spec.sensors.names)
    msg.sensor_bits = [] if bits is None else [int(b) for b in bits]
    msg.row = int(row)
    msg.actuator_names = list(spec.actuators.names)
    msg.actuator_bits = [int(b) for b in actuators]
    msg.stopped = stopped
    return msg
