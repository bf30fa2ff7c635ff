"""The paper's two tasks, each defined once: table spec, paper GA defaults, parameters, scoring.

A :class:`Task` names everything about a task that needs no physics: the
behavior table it evolves, the paper's generations and mutation rate, the
parameter dataclass (every number of the task, validated, with the allowed
agent counts) and the episode scoring. ebts_sim adds only the PyBullet worlds
that simulate a task; anything that must check or explain a task (the
coordinator, ``evolve``, an agent node on a robot) reads it here.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from ..spec import TableSpec
from .collective import COLLECTIVE, CollectiveParams
from .hand import HAND, HandParams
from .params import TaskParams
from .scoring import BEHAVIOURS, Behaviour, EpisodeOutcome, Evaluation, ScoringParams, score_episode, total


@dataclass(frozen=True)
class Task:
    """One task: what its table maps, its paper GA settings and its parameter type."""

    name: str
    spec: TableSpec
    params_type: type[TaskParams]
    paper_generations: int
    paper_mutation_rate: float
    summary: str

    def params(self, overrides: Mapping[str, Any] | None = None) -> TaskParams:
        """The task's parameters with ``overrides`` applied; ValueError names a bad key or value."""
        return self.params_type.from_dict(overrides or {})

    def checked_params(self, agents: int, overrides: Mapping[str, Any] | None = None) -> TaskParams:
        """Parameters as ``params`` does, also checking that ``agents`` agents fit them."""
        params = self.params(overrides)
        params.check_agents(agents)
        return params

    def recorded_params(self, agents: int, recorded: Mapping[str, Any]) -> TaskParams:
        """The parameters a record holds (run.json, a bag's RunInfo), checked for ``agents`` agents.

        A reading the record lacks was not a parameter when it was written:
        it takes the value every run had then (``TaskParams.READINGS``), not today's default.
        """
        params = self.params_type.from_record(recorded)
        params.check_agents(agents)
        return params


TASKS: dict[str, Task] = {
    'collective': Task(
        'collective',
        COLLECTIVE,
        CollectiveParams,
        paper_generations=2000,
        paper_mutation_rate=0.01,  # paper: 2,000 generations, Pm 1 %
        summary='collective object transport by 1..8 mobile robots',
    ),
    'hand': Task(
        'hand',
        HAND,
        HandParams,
        paper_generations=1000,
        paper_mutation_rate=0.10,  # paper: 1,000 generations, Pm 10 %
        summary='object transfer by the fingertips of 1 or 2 hands (2 or 4 fingertips)',
    ),
}


def get_task(name: str) -> Task:
    """The task called ``name``; ValueError names the known tasks."""
    try:
        return TASKS[name]
    except (KeyError, TypeError):
        raise ValueError(f'task must be one of {", ".join(sorted(TASKS))}, got {name!r}') from None


__all__ = [
    'BEHAVIOURS',
    'Behaviour',
    'COLLECTIVE',
    'HAND',
    'TASKS',
    'CollectiveParams',
    'EpisodeOutcome',
    'Evaluation',
    'HandParams',
    'ScoringParams',
    'Task',
    'TaskParams',
    'get_task',
    'score_episode',
    'total',
]
