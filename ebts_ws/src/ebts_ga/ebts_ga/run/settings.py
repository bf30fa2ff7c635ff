"""The coordinator's parameters (declared once) and their resolution, without ROS.

:func:`resolve_coordinator_settings` splits the checked parameter values into
the :class:`~ebts_ga.run.config.RunConfig` of a new run (None when resuming:
the run's own ``run.json`` fixes it) and the :class:`CoordinatorOptions`,
how this coordinator session works (workers, timeouts, output). Every bad
value is a SettingsError before anything is started or written.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from .config import RunConfig, SettingsError, resolve_run_config
from .key import key_path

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
    'max_batch': (64, "most genomes' worth of episodes in one request"),
    'max_attempts': (
        3,
        'failed evaluations of one episode (error answers; malformed ones never count) before the run stops',
    ),
    'min_workers': (
        1,
        'workers that must hold the run before work starts (local ones are always awaited; 2 with verify_fraction)',
    ),
    'worker_wait': (120.0, 'seconds to wait for a first worker before giving up (and for min_workers)'),
    'progress': (True, 'show a progress bar on stderr'),
    'auth_key_file': ('', "run key signing the run's traffic ('' = $EBTS_AUTH_KEY_FILE; neither = unsigned)"),
    'verify_fraction': (
        0.0,
        'fraction of simulated episodes repeated on a second worker; any difference stops the run',
    ),
    'skip_evaluations': (True, 'reuse every episode that agrees with a simulated one on every row it used (exact)'),
    'share_by_speed': (True, "cut each worker's share in proportion to its measured rate (false: equal shares)"),
}


@dataclass(frozen=True, kw_only=True)
class CoordinatorOptions:
    """How one coordinator session runs (none of it changes a run's result)."""

    local_workers: int  # worker processes to start here (-1 resolved to the core count)
    output_dir: str
    resume: str
    heartbeat_timeout: float
    request_timeout: float
    max_batch: int
    max_attempts: int
    min_workers: int
    worker_wait: float
    progress: bool
    auth_key_file: str  # '' = no key
    verify_fraction: float
    skip_evaluations: bool
    share_by_speed: bool


def resolve_coordinator_settings(values: Mapping[str, Any]) -> tuple[RunConfig | None, CoordinatorOptions]:
    """Checked parameter values (see PARAMETERS) -> (config of a new run or None to resume, options)."""
    v = dict(values)
    for name in ('heartbeat_timeout', 'request_timeout', 'worker_wait'):
        if not float(v[name]) > 0:
            raise SettingsError(f'{name} must be > 0, got {v[name]}')
    for name in ('max_batch', 'max_attempts', 'min_workers'):
        if int(v[name]) < 1:
            raise SettingsError(f'{name} must be >= 1, got {v[name]}')
    verify_fraction = float(v['verify_fraction'])
    if not 0.0 <= verify_fraction <= 1.0:
        raise SettingsError(f'verify_fraction must be in [0, 1], got {v["verify_fraction"]}')
    workers = int(v['workers'])
    if workers < -1:
        raise SettingsError(f'workers must be -1 (one per core), 0 or a count, got {workers}')
    options = CoordinatorOptions(
        local_workers=(os.cpu_count() or 1) if workers < 0 else workers,
        output_dir=str(v['output_dir']),
        resume=str(v['resume']),
        heartbeat_timeout=float(v['heartbeat_timeout']),
        request_timeout=float(v['request_timeout']),
        max_batch=int(v['max_batch']),
        max_attempts=int(v['max_attempts']),
        min_workers=max(int(v['min_workers']), 2 if verify_fraction > 0 else 1),  # a check needs two workers
        worker_wait=float(v['worker_wait']),
        progress=bool(v['progress']),
        auth_key_file=key_path(str(v['auth_key_file'])),
        verify_fraction=verify_fraction,
        skip_evaluations=bool(v['skip_evaluations']),
        share_by_speed=bool(v['share_by_speed']),
    )
    if options.resume:
        return None, options
    config = resolve_run_config(
        task=str(v['task']),
        agents=int(v['agents']),
        generations=int(v['generations']),
        population=int(v['population']),
        elites=int(v['elites']),
        crossover=str(v['crossover']),
        crossover_rate=float(v['crossover_rate']),
        crossover_points=int(v['crossover_points']),
        mutation_rate=float(v['mutation_rate']),
        seed=int(v['seed']),
        task_params=str(v['task_params']),
        run_id=str(v['run_id']),
    )
    return config, options
