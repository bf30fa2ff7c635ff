"""A made-up run, written as a coordinator writes one: for tests and benchmarks of the bag tools.

:func:`write_run_bag` writes a run directory (run.json plus the rosbag2 bag
of RunInfo, Individuals, GenerationStats, best tables and worker events)
with EBTS's real writer and message converters. Its individuals are random
genomes; given an evaluator, their fitness, episodes and row usage are the
real evaluator's (so ``replay`` can check them), otherwise made-up numbers
(for size and speed).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
from builtin_interfaces.msg import Time

from ebts_msgs.msg import EpisodeResult, WorkerEvent

from ..core import GenerationRecord
from ..recording.bag_writer import BagWriter
from ..ros import interfaces as ifc
from ..ros.convert import episode_msgs, individual_msg, run_info_msg, stats_msg, table_msg, worker_event_msg
from ..ros.recorded_qos import recorded_qos
from ..run.config import resolve_run_config
from ..run.coordination import RECORDED  # the topics a coordinator records
from ..run.store import RunStore

T0 = 1_800_000_000 * 10**9  # log time of the first message
STEP = 10_000_000  # 10 ms between messages


def write_run_bag(
    output_dir: Path,
    *,
    run_id: str = 'synthetic',
    task: str = 'collective',
    agents: int = 2,
    generations: int = 4,
    population: int = 4,
    seed: int = 1,
    evaluator: Any = None,
    close: bool = True,
) -> tuple[Path, BagWriter]:
    """A run directory ``output_dir/run_id`` whose bag holds ``generations`` generations; (directory, writer).

    ``evaluator`` (an ``ebts_sim.evaluators`` evaluator of this task and
    agents) scores the genomes; without one, the numbers are made up.
    """
    config = resolve_run_config(
        task=task, agents=agents, generations=generations, population=population, seed=seed, run_id=run_id
    )
    store = RunStore.create(output_dir, config)
    store.lock.release()  # this process writes the bag itself; a tool or a resume may take the run over
    bag = store.bag
    for topic in RECORDED:
        bag.add_topic(topic.name, topic.type_name, recorded_qos(topic.qos))
    clock = iter(range(T0, T0 + 10**15, STEP))
    spec = config.spec
    rng = np.random.default_rng(seed)
    bag.write(ifc.RUN_INFO.name, run_info_msg(config, Time(sec=1_800_000_000)), next(clock))
    for w in ('w0', 'w1'):
        event = worker_event_msg(run_id, w, WorkerEvent.JOINED, 'joined', Time(sec=1_800_000_000))
        bag.write(ifc.WORKER_EVENTS.name, event, next(clock))
    best = -math.inf
    best_genome = np.zeros(spec.genome_length, dtype=np.uint8)  # replaced by the first individual
    evaluations = 0
    for g in range(generations):
        genomes = rng.integers(0, 2, size=(population, spec.genome_length), dtype=np.uint8)
        if evaluator is not None:
            batch = evaluator.evaluate(list(genomes))
            scored = [episode_msgs(e.episodes, batch.episode_usage[k]) for k, e in enumerate(batch.evaluations)]
        else:
            scored = [
                [
                    EpisodeResult(
                        episode=e,
                        e1=float(rng.random() * 100),
                        e2=0.0,
                        delivery_frame=-1,
                        row_usage=rng.integers(0, 60, spec.rows).tolist(),
                    )
                    for e in range(8)
                ]
                for _ in range(population)
            ]
        fitness = []
        for k, episodes in enumerate(scored):
            individual = individual_msg(run_id, g, k, genomes[k], episodes, f'w{k % 2}')
            bag.write(ifc.INDIVIDUALS.name, individual, next(clock))
            value = individual.fitness
            fitness.append(value)
            if value > best:
                best, best_genome = value, genomes[k]
        evaluations += population
        values = np.array(fitness)
        record = GenerationRecord(
            g, float(values.max()), float(values.mean()), float(values.min()), float(values.std()), evaluations, 0
        )
        bag.write(
            ifc.GENERATIONS.name,
            stats_msg(run_id, record, spec.genome_length, 1.0 + g, 40.0, 2, evaluations, 8 * evaluations),
            next(clock),
        )
        best_table = table_msg(run_id, spec, best_genome, best, g, seed, config.params().readings())  # as a coordinator
        bag.write(ifc.BEST_TABLE.name, best_table, next(clock))
        bag.flush()
    if close:
        bag.close()
    return store.directory, bag
