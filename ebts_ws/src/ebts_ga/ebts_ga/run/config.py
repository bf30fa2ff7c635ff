"""What fixes a run, resolved and checked in one place: the coordinator, ``evolve`` and resume use it.

:func:`resolve_run_config` turns the user's settings (ROS parameters of the
coordinator, arguments of ``evolve``) into a :class:`RunConfig`: the task and
its every parameter (defaults with the overrides applied), the agent count
the task allows, the GA configuration with the task's paper defaults filled
in, the number of generations and the run id. Every problem is a
:class:`SettingsError` with a one-line message, raised before any directory,
worker or physics world exists. ``RunConfig.to_dict`` is ``run.json``;
``RunConfig.from_dict`` reads it back, checked the same way, for resume.
"""

from __future__ import annotations

import re
import secrets
import socket
from collections.abc import Mapping
from dataclasses import dataclass
from datetime import UTC, datetime
from typing import Any

from .. import __version__
from ..core import GAConfig, SimpleGA, TableSpec, Task, TaskParams, get_task
from ..core.typed_values import json_object

_RUN_ID = re.compile(r'[A-Za-z0-9][A-Za-z0-9._-]*')


class SettingsError(ValueError):
    """A setting of a run has a bad value; the message names it."""


@dataclass(frozen=True, kw_only=True)
class RunConfig:
    """Everything that fixes a run (what ``run.json`` holds)."""

    run_id: str
    task: str
    agents: int
    generations: int  # incl. generation 0
    ga: GAConfig
    task_params: dict[str, Any]  # every task parameter, as plain data
    ebts_version: str = __version__
    created: str = ''  # UTC, %Y%m%d-%H%M%S
    host: str = ''

    @property
    def task_definition(self) -> Task:
        """The task's definition in the core."""
        return get_task(self.task)

    @property
    def spec(self) -> TableSpec:
        """The task's table spec."""
        return self.task_definition.spec

    def params(self) -> TaskParams:
        """The task parameters as their dataclass."""
        return self.task_definition.params(self.task_params)

    def new_ga(self) -> SimpleGA:
        """A fresh GA for this run."""
        return SimpleGA(self.ga)

    @property
    def title(self) -> str:
        """A caption for plots: task, agents and run id."""
        return f'EBTS {self.task}, {self.agents} agents, run {self.run_id}'

    def to_dict(self) -> dict[str, Any]:
        """The plain-data form (``run.json``)."""
        return {
            'run_id': self.run_id,
            'task': self.task,
            'agents': self.agents,
            'generations': self.generations,
            'ga': self.ga.to_dict(),
            'task_params': self.task_params,
            'ebts_version': self.ebts_version,
            'created': self.created,
            'host': self.host,
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> 'RunConfig':
        """Inverse of ``to_dict``, checked; SettingsError says what is wrong."""
        try:
            ga = _ga_config(dict(data['ga']))
            task = get_task(data['task'])
            agents = int(data['agents'])
            params = task.recorded_params(agents, data['task_params']).to_dict()
            return cls(
                run_id=_checked_run_id(str(data['run_id'])),
                task=task.name,
                agents=agents,
                generations=int(data['generations']),
                ga=ga,
                task_params=params,
                ebts_version=str(data.get('ebts_version', '')),
                created=str(data.get('created', '')),
                host=str(data.get('host', '')),
            )
        except SettingsError:
            raise
        except (KeyError, TypeError, ValueError) as exc:
            raise SettingsError(f'not a valid run configuration: {exc}') from None


def _ga_config(values: dict[str, Any]) -> GAConfig:
    try:
        return GAConfig(**values)
    except TypeError as exc:
        raise SettingsError(f'GA settings: {exc}') from None
    except ValueError as exc:
        raise SettingsError(str(exc)) from None


def _checked_run_id(run_id: str) -> str:
    if not _RUN_ID.fullmatch(run_id):
        raise SettingsError(f"run_id may hold letters, digits, '.', '_' and '-' only, got {run_id!r}")
    return run_id


def parse_task_params(text: str | Mapping[str, Any] | None) -> dict[str, Any]:
    """Task parameter overrides from a JSON object text (or a mapping, or nothing)."""
    if text is None:
        return {}
    if isinstance(text, Mapping):
        return dict(text)
    try:
        return json_object('task_params', text)
    except ValueError as exc:
        raise SettingsError(str(exc)) from None


def resolve_run_config(
    *,
    task: str = 'collective',
    agents: int = 2,
    generations: int = 0,
    population: int = 10,
    elites: int = 2,
    crossover: str = 'uniform',
    crossover_rate: float = 1.0,
    crossover_points: int = 2,
    mutation_rate: float | None = None,
    seed: int = 0,
    task_params: str | Mapping[str, Any] | None = None,
    run_id: str = '',
) -> RunConfig:
    """Check the settings of a new run and fill in the task's defaults.

    ``generations`` 0 and ``mutation_rate`` None (or negative) take the task's
    paper values; ``run_id`` '' makes ``<task>-<agents>a-s<seed>-<UTC time>-<random>``.
    """
    definition = get_task(task)
    overrides = parse_task_params(task_params)
    try:
        params = definition.checked_params(int(agents), overrides)
    except ValueError as exc:
        message = str(exc)
        raise SettingsError(message if message.startswith('agents ') else f'task_params: {message}') from None
    if generations < 0:
        raise SettingsError(f'generations must be >= 0, got {generations}')
    if seed < 0:
        raise SettingsError(f'seed must be >= 0, got {seed}')
    rate = definition.paper_mutation_rate if mutation_rate is None or mutation_rate < 0 else float(mutation_rate)
    ga = _ga_config(
        {
            'genome_length': definition.spec.genome_length,
            'population': int(population),
            'elites': int(elites),
            'crossover': str(crossover),
            'crossover_rate': float(crossover_rate),
            'crossover_points': int(crossover_points),
            'mutation_rate': rate,
            'seed': int(seed),
        }
    )
    stamp = datetime.now(UTC).strftime('%Y%m%d-%H%M%S')
    run_id = _checked_run_id(run_id) if run_id else f'{task}-{agents}a-s{seed}-{stamp}-{secrets.token_hex(2)}'
    return RunConfig(
        run_id=run_id,
        task=task,
        agents=int(agents),
        generations=generations or definition.paper_generations,
        ga=ga,
        task_params=params.to_dict(),
        created=stamp,
        host=socket.gethostname(),
    )
