"""``ros2 run ebts_ga coordinator``: a whole evolution over ROS 2 workers, recorded to MCAP.

The coordinator publishes the run's parameters (latched), waits for workers,
hands each generation's genomes to them (see ebts_ga.scheduler), drives the
simple GA with their fitness, records every generation to the run's bag and
checkpoint, publishes generation statistics and the best table (latched),
and at the end writes the best table, its rules and the fitness plot into
the run directory, whose path it prints on stdout.

Parameters (``--ros-args -p name:=value`` or ``--params-file``): see
``PARAMETERS`` below or ``ros2 run ebts_ga coordinator --help``.
"""
from __future__ import annotations

import json
import math
import os
import re
import secrets
import socket
import sys
import time
from dataclasses import dataclass
from datetime import datetime, timezone

import numpy as np
import rclpy
from ebts_msgs.msg import BehaviorTable as BehaviorTableMsg
from ebts_msgs.msg import (EvaluationRequest, EvaluationResult, Fitness, GenerationStats, Genome, Individual, RunInfo,
                           WorkerEvent, WorkerStatus)
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from tqdm import tqdm

from .. import __version__
from ..core import TASK_DEFAULTS, GAConfig, SimpleGA, spec_for_task
from ..local_workers import LocalWorkers
from ..recording.bag_writer import BagWriter
from ..ros import interfaces as ifc
from ..ros.convert import bits_to_msg, stats_msg, table_msg
from ..ros.lifecycle import node_main
from ..ros.parameters import declare_and_read, usage_text
from ..run_outputs import write_run_outputs
from ..run_store import RunStore, RunStoreError
from ..scheduler import Scheduler

PARAMETERS: dict[str, tuple[object, str]] = {
    'task': ('collective', 'task to evolve: collective or hand'),
    'agents': (2, 'agents per arena (robots or fingertips)'),
    'generations': (0, "generations incl. the initial one (0 = the task's paper value: 2000 / 1000)"),
    'population': (10, 'population size N (= children per generation)'),
    'elites': (2, 'elites carried into the next generation'),
    'crossover': ('uniform', 'uniform, one_point or multi_point'),
    'crossover_rate': (1.0, 'probability Pc that a pair is crossed'),
    'crossover_points': (2, 'cut points of multi_point crossover'),
    'mutation_rate': (-1.0, "per-bit mutation Pm (negative = the task's paper value: 0.01 / 0.10)"),
    'seed': (0, 'seed of the run: same seed, same result'),
    'workers': (-1, 'local worker processes to start (-1 = one per core, 0 = only workers started elsewhere)'),
    'output_dir': ('runs', 'the run directory is <output_dir>/<run id>'),
    'resume': ('', 'run directory of an interrupted run to continue'),
    'run_id': ('', "run id ('' = <task>-<agents>a-s<seed>-<UTC time>-<random>)"),
    'task_params': ('', 'JSON object overriding task parameters, e.g. {"robot_radius": 25}'),
    'heartbeat_timeout': (3.0, 'seconds of silence after which a worker is lost and its work re-assigned'),
    'request_timeout': (600.0, 'seconds after which an unanswered request is re-assigned'),
    'max_batch': (64, 'most genomes in one request'),
    'min_workers': (1, 'workers that must hold the run before work starts (local workers are always awaited)'),
    'worker_wait': (120.0, 'seconds to wait for a first worker before giving up (and for min_workers)'),
    'progress': (True, 'show a progress bar on stderr'),
}


class SettingsError(ValueError):
    """A parameter has a bad value; the message names it."""


@dataclass(frozen=True)
class Settings:
    """The coordinator's parameters, checked."""

    values: dict[str, object]

    def __getattr__(self, name: str):
        try:
            return self.values[name]
        except KeyError:
            raise AttributeError(name) from None


def _check(values: dict[str, object]) -> Settings:
    v = dict(values)
    if v['task'] not in TASK_DEFAULTS:
        raise SettingsError(f"task must be one of {sorted(TASK_DEFAULTS)}, got {v['task']!r}")
    for name in ('agents', 'population'):
        if int(v[name]) < 1:
            raise SettingsError(f'{name} must be >= 1, got {v[name]}')
    if int(v['generations']) < 0:
        raise SettingsError(f"generations must be >= 0, got {v['generations']}")
    if float(v['heartbeat_timeout']) <= 0 or float(v['request_timeout']) <= 0 or int(v['max_batch']) < 1:
        raise SettingsError('heartbeat_timeout, request_timeout and max_batch must be positive')
    if v['task_params']:
        try:
            overrides = json.loads(str(v['task_params']))
        except ValueError as exc:
            raise SettingsError(f'task_params is not JSON: {exc}') from None
        if not isinstance(overrides, dict):
            raise SettingsError('task_params must be a JSON object')
    if int(v['seed']) < 0:
        raise SettingsError(f"seed must be >= 0, got {v['seed']}")
    if v['run_id'] and not re.fullmatch(r'[A-Za-z0-9][A-Za-z0-9._-]*', str(v['run_id'])):
        raise SettingsError(f"run_id may hold letters, digits, '.', '_' and '-' only, got {v['run_id']!r}")
    return Settings(v)


def _task_parameters(task: str, overrides: dict) -> dict:
    """Every task parameter, when the simulator package is installed here; else the overrides."""
    try:
        from ebts_sim.tasks import task_parameters
    except ImportError:
        return overrides
    return task_parameters(task, overrides)


def new_run_config(s: Settings) -> dict:
    """Everything that fixes a new run, from the parameters."""
    spec = spec_for_task(str(s.task))
    defaults = TASK_DEFAULTS[str(s.task)]
    overrides = json.loads(str(s.task_params)) if s.task_params else {}
    ga = GAConfig(genome_length=spec.genome_length, population=int(s.population), elites=int(s.elites),
                  crossover=str(s.crossover), crossover_rate=float(s.crossover_rate),
                  crossover_points=int(s.crossover_points),
                  mutation_rate=defaults.mutation_rate if float(s.mutation_rate) < 0 else float(s.mutation_rate),
                  seed=int(s.seed))
    stamp = datetime.now(timezone.utc).strftime('%Y%m%d-%H%M%S')
    run_id = str(s.run_id) or f'{s.task}-{s.agents}a-s{s.seed}-{stamp}-{secrets.token_hex(2)}'
    return {'run_id': run_id, 'task': str(s.task), 'agents': int(s.agents),
            'generations': int(s.generations) or defaults.generations,
            'ga': ga.to_dict(), 'task_params': _task_parameters(str(s.task), overrides),
            'ebts_version': __version__, 'created': stamp, 'host': socket.gethostname()}


class Coordinator(Node):
    """Runs one evolution (new or resumed) to its end."""

    def __init__(self, stop):
        super().__init__('ebts_coordinator')
        self._stop = stop
        self.settings = _check(declare_and_read(self, PARAMETERS))
        s = self.settings
        self.store = RunStore.resume(str(s.resume)) if s.resume else RunStore.create(str(s.output_dir),
                                                                                        new_run_config(s))
        cfg = self.store.config
        self.run_id = self.store.run_id
        self.spec = spec_for_task(cfg['task'])
        self.generations = int(cfg['generations'])
        self.ga = (SimpleGA.from_dict(self.store.checkpoint['ga'], self.store.history()) if self.store.checkpoint
                   else SimpleGA(GAConfig(**cfg['ga'])))
        self.elapsed_before = float(self.store.checkpoint.get('elapsed_s', 0.0)) if self.store.checkpoint else 0.0
        self.bag: BagWriter = self.store.bag
        for topic in (ifc.RUN_INFO, ifc.INDIVIDUALS, ifc.GENERATIONS, ifc.BEST_TABLE, ifc.WORKER_EVENTS):
            self.bag.add_topic(topic.name, topic.type_name, topic.record_qos)
        self.scheduler = Scheduler(heartbeat_timeout=float(s.heartbeat_timeout),
                                   request_timeout=float(s.request_timeout), max_batch=int(s.max_batch),
                                   first_request_id=secrets.randbelow(1 << 40) + 1)
        self.pub_run = self.create_publisher(RunInfo, ifc.RUN_INFO.name, ifc.RUN_INFO.qos)
        self.pub_requests = self.create_publisher(EvaluationRequest, ifc.REQUESTS.name, ifc.REQUESTS.qos)
        self.pub_stats = self.create_publisher(GenerationStats, ifc.GENERATIONS.name, ifc.GENERATIONS.qos)
        self.pub_best = self.create_publisher(BehaviorTableMsg, ifc.BEST_TABLE.name, ifc.BEST_TABLE.qos)
        self.pub_individuals = self.create_publisher(Individual, ifc.INDIVIDUALS.name, ifc.INDIVIDUALS.qos)
        self.pub_events = self.create_publisher(WorkerEvent, ifc.WORKER_EVENTS.name, ifc.WORKER_EVENTS.qos)
        self.create_subscription(WorkerStatus, ifc.WORKERS.name, self._on_heartbeat, ifc.WORKERS.qos)
        self.create_subscription(EvaluationResult, ifc.RESULTS_TOPIC.name, self._on_result, ifc.RESULTS_TOPIC.qos)
        self.run_info = self._run_info_msg()
        self.pub_run.publish(self.run_info)
        self.bag.write(ifc.RUN_INFO.name, self.run_info)
        self.bag.flush()
        self.batch: np.ndarray | None = None
        self._started_work = False
        self.generation_started = time.monotonic()
        self.started = time.monotonic()
        self.individuals: dict[int, Individual] = {}
        saved_usage = (self.store.checkpoint or {}).get('usage', {})
        self.usage: dict[bytes, list[int]] = {bytes.fromhex(k): v for k, v in saved_usage.items()}
        self.done = self.ga.generation + 1 >= self.generations
        self.progress = tqdm(total=self.generations, initial=self.ga.generation + 1, unit='gen', file=sys.stderr,
                             desc=self.run_id, disable=not bool(s.progress), dynamic_ncols=True)
        workers = int(s.workers)
        count = (os.cpu_count() or 1) if workers < 0 else workers
        self.local = LocalWorkers(count, self.run_id, self.store.directory / 'workers')
        for worker_id, proc in self.local.procs:
            self._event(worker_id, WorkerEvent.SPAWNED, f'pid {proc.pid}')
        self.get_logger().info(f'run {self.run_id} in {self.store.directory}: {self.spec.task}, '
                               f'{cfg["agents"]} agents, generations {self.ga.generation + 1}..{self.generations - 1}, '
                               f'{count} local workers')

    def _run_info_msg(self) -> RunInfo:
        cfg = self.store.config
        msg = RunInfo()
        msg.stamp = self.get_clock().now().to_msg()
        msg.run_id = self.run_id
        msg.task = cfg['task']
        msg.agents = int(cfg['agents'])
        msg.genome_length = self.spec.genome_length
        msg.task_params_json = json.dumps(cfg['task_params'], sort_keys=True)
        msg.ga_params_json = json.dumps({**cfg['ga'], 'generations': cfg['generations']}, sort_keys=True)
        msg.ebts_version = cfg['ebts_version']
        return msg

    # -- callbacks ------------------------------------------------------------------------
    def _event(self, worker_id: str, kind: int, detail: str = '') -> None:
        msg = WorkerEvent()
        msg.stamp = self.get_clock().now().to_msg()
        msg.run_id = self.run_id
        msg.worker_id = worker_id
        msg.event = kind
        msg.detail = detail
        self.pub_events.publish(msg)
        self.bag.write(ifc.WORKER_EVENTS.name, msg)
        if kind in (WorkerEvent.LOST, WorkerEvent.LATE_RESULT, WorkerEvent.ERROR_RESULT, WorkerEvent.EXITED):
            self.get_logger().warning(f'worker {worker_id}: {detail}')

    def _on_heartbeat(self, msg: WorkerStatus) -> None:
        news = self.scheduler.heartbeat(msg.worker_id, self.run_id in msg.runs, time.monotonic())
        if news == 'joined':
            self._event(msg.worker_id, WorkerEvent.JOINED, f'{msg.hostname} pid {msg.pid}')
        elif news == 'returned':
            self._event(msg.worker_id, WorkerEvent.RETURNED, 'heartbeats again')

    def _on_result(self, msg: EvaluationResult) -> None:
        if msg.run_id != self.run_id or self.batch is None:
            return
        assignment = self.scheduler.answer(msg.request_id, msg.worker_id)
        if assignment is None:
            self._event(msg.worker_id, WorkerEvent.LATE_RESULT,
                        f'request {msg.request_id} was answered already or re-assigned; ignored')
            return
        wanted = set(assignment.indices)
        for result in msg.results:
            if assignment.generation != self.scheduler.generation:
                break      # that generation is complete (its last answer came in this message)
            if result.generation != assignment.generation or result.index not in wanted:
                continue
            wanted.discard(result.index)
            self._accept(result, msg.worker_id)
        # indices the answer left out go back to the pool by themselves

    def _accept(self, result: Fitness, worker_id: str) -> None:
        fitness = float(result.fitness)
        if result.status != Fitness.STATUS_OK:
            self._event(worker_id, WorkerEvent.ERROR_RESULT, f'genome {result.index}: status {result.status}: '
                                                              f'{result.error}')
            fitness = math.nan
        individual = Individual()
        individual.run_id = self.run_id
        individual.generation = result.generation
        individual.index = result.index
        individual.bits = bits_to_msg(self.batch[result.index])
        individual.fitness = fitness
        individual.episodes = list(result.episodes)
        individual.row_usage = list(result.row_usage)
        individual.worker_id = worker_id
        self.individuals[result.index] = individual
        self.scheduler.done(result.index)
        record = self.ga.report(result.index, fitness)
        if record is not None:
            self._generation_complete(record)

    # -- generations ----------------------------------------------------------------------
    def _generation_complete(self, record) -> None:
        now = time.monotonic()
        rate = len(self.individuals) / max(now - self.generation_started, 1e-9)
        finished, self.individuals = self.individuals, {}
        population_keys = {g.tobytes() for g in self.ga.population}
        self.usage = {k: v for k, v in self.usage.items() if k in population_keys}
        for ind in finished.values():
            key = np.asarray(list(ind.bits), dtype=np.uint8).tobytes()
            if key in population_keys:
                self.usage[key] = list(ind.row_usage)
        elapsed = self.elapsed_before + now - self.started
        checkpoint = {'ga': self.ga.to_dict(include_history=False), 'elapsed_s': elapsed,
                      'usage': {k.hex(): v for k, v in self.usage.items()}}
        best, best_fitness = self.ga.best()
        self.batch = None
        if record.generation + 1 >= self.generations:
            self.done = True
        else:
            self._dispatch(now)   # workers start on the next generation while this one is written
        for index in sorted(finished):
            self.bag.write(ifc.INDIVIDUALS.name, finished[index])
            self.pub_individuals.publish(finished[index])
        stats = stats_msg(self.run_id, record, self.spec.genome_length, elapsed, rate,
                          len(self.scheduler.alive_workers()))
        self.bag.write(ifc.GENERATIONS.name, stats)
        self.pub_stats.publish(stats)
        table = table_msg(self.run_id, self.spec, best, best_fitness, record.generation,
                          int(self.store.config['ga']['seed']))
        self.bag.write(ifc.BEST_TABLE.name, table)
        self.pub_best.publish(table)
        self.bag.flush()
        self.store.save_checkpoint(checkpoint, record)   # after the flush: the bag holds this generation
        self.progress.set_postfix(best=f'{record.best:.1f}', mean=f'{record.mean:.1f}', evals_s=f'{rate:.1f}',
                                  workers=len(self.scheduler.alive_workers()))
        self.progress.update(1)

    def _dispatch(self, now: float) -> None:
        """Ask the GA for the next batch if needed, and send work to idle workers."""
        if self.batch is None:
            self.batch = self.ga.ask()
            self.generation_started = now
            self.scheduler.start_generation(self.ga.generation + 1, [int(i) for i in self.ga.missing])
        for a in self.scheduler.assign(now):
            request = EvaluationRequest()
            request.run_id = self.run_id
            request.worker_id = a.worker_id
            request.request_id = a.request_id
            for index in a.indices:
                genome = Genome()
                genome.run_id = self.run_id
                genome.generation = a.generation
                genome.index = index
                genome.bits = bits_to_msg(self.batch[index])
                request.genomes.append(genome)
            self.pub_requests.publish(request)

    def _tick(self) -> None:
        now = time.monotonic()
        events = self.scheduler.check(now)
        for worker_id in events.lost:
            self._event(worker_id, WorkerEvent.LOST,
                        f'no heartbeat for {self.scheduler.heartbeat_timeout:.1f} s; its work is re-assigned')
        for a in events.timed_out:
            self._event(a.worker_id, WorkerEvent.LOST, f'request {a.request_id} unanswered; re-assigned')
        for worker_id, code in self.local.exited():
            self._event(worker_id, WorkerEvent.EXITED, f'local worker exited with status {code}')
        if not self.done and self._ready(now):
            self._dispatch(now)

    def _ready(self, now: float) -> bool:
        """Work starts once min_workers and every local worker hold the run (after worker_wait: anyone)."""
        if self._started_work:
            return True
        alive = set(self.scheduler.alive_workers())
        local = {worker_id for worker_id, _ in self.local.procs}
        enough = len(alive) >= int(self.settings.min_workers) and local <= alive
        if alive and (enough or now - self.started > float(self.settings.worker_wait)):
            self._started_work = True
        return self._started_work

    def run(self) -> int:
        """Spin until the run is complete or a stop signal comes; returns the exit status."""
        waiting_since = time.monotonic()
        executor = SingleThreadedExecutor()
        executor.add_node(self)
        status = 0
        try:
            while not self.done and not self._stop.is_set():
                executor.spin_once(timeout_sec=0.1)  # callbacks wake it at once; 0.1 s bounds timeout checks
                self._tick()
                if not self.scheduler.alive_workers():
                    if time.monotonic() - waiting_since > float(self.settings.worker_wait):
                        self.get_logger().error(f'no worker for {self.settings.worker_wait:.0f} s; giving up '
                                                '(start workers with `ros2 run ebts_sim worker`)')
                        status = 3
                        break
                else:
                    waiting_since = time.monotonic()
        finally:
            executor.remove_node(self)
            self.finish()
        if self._stop.is_set() and not self.done:
            self.get_logger().info(f'interrupted after generation {self.ga.generation}; '
                                   f'resume with -p resume:={self.store.directory}')
        return status

    def finish(self) -> None:
        """Write the outputs, close the bag, stop the local workers."""
        self.progress.close()
        self.local.stop()
        if self.ga.population is not None:
            best, fitness = self.ga.best()
            usage = self.usage.get(best.tobytes())
            write_run_outputs(self.store.directory, self.spec, best, fitness, self.ga.history,
                              {'run_id': self.run_id, 'generation': self.ga.generation,
                               'seed': int(self.store.config['ga']['seed']), 'agents': self.store.config['agents'],
                               'ga': self.store.config['ga'], 'search_space': self.ga.search_space().describe()},
                              None if usage is None else np.asarray(usage),
                              title=f'EBTS {self.spec.task}, {self.store.config["agents"]} agents, run {self.run_id}')
        self.bag.close()


def _run(stop) -> int:
    node = Coordinator(stop)
    try:
        status = node.run()
        if status == 0:  # finished, or interrupted cleanly (resumable)
            print(node.store.directory.resolve(), flush=True)
        return status
    finally:
        node.destroy_node()


def main(args=None) -> int:
    """Entry point of ``ros2 run ebts_ga coordinator``."""
    usage = usage_text('ebts_ga coordinator', 'Runs an EBTS evolution over ROS 2 simulator workers and '
                       'records it to <output_dir>/<run id>.', PARAMETERS)
    return node_main('coordinator', usage, args, _run,
                     (SettingsError, RunStoreError, ValueError, RuntimeError))


if __name__ == '__main__':
    sys.exit(main())
