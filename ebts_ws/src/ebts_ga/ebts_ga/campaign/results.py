"""What a campaign's bags say, condition by condition: fitness curves, final fitness, deliveries, trials.

Everything here is read from the runs' bags alone (run info, generation
statistics, individuals), not from the runs' other files, so a report can be
made from bags copied from anywhere. ROS-free: ebts_ga.recording reads them.
"""

from __future__ import annotations

import json
import math
import statistics
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..core import get_task
from ..core.tasks import BEHAVIOURS
from ..recording.bag_files import BagError, open_bag
from ..ros import topic_names


class ResultsError(ValueError):
    """A campaign or a run's bag cannot give results; the message says why."""


@dataclass(frozen=True)
class EpisodeOutcome:
    """One episode of a recorded individual."""

    episode: int
    e1: float
    e2: float
    delivered: bool  # the object entered the goal and counted (E2 > 0)
    ends_inside: bool  # the object is inside the goal at the end
    behaviour: dict[str, int] | None = None  # core.tasks.Behaviour's counts; None: recorded before they were


@dataclass(frozen=True)
class RunResults:
    """One run's record: its condition, its best-fitness curve, its best individual and what it spent."""

    name: str
    task: str
    agents: int
    seed: int
    planned_generations: int
    best_curve: tuple[float, ...]  # the population's best fitness, generation by generation (complete ones)
    evaluations: int  # trials spent (the paper's count)
    simulations: int  # of those, simulated on at least one episode
    log2_search_space: float
    elapsed_s: float
    best_generation: int
    best_index: int
    best_fitness: float
    best_episodes: tuple[EpisodeOutcome, ...]
    task_params: dict[str, Any]  # every task parameter the run used (its run info)

    @property
    def finished(self) -> bool:
        """Whether every planned generation is in the bag."""
        return len(self.best_curve) >= self.planned_generations

    @property
    def final_best(self) -> float:
        """The best fitness of the last generation."""
        return self.best_curve[-1]

    @property
    def deliveries(self) -> int:
        """Episodes of the best individual whose object ends inside the goal."""
        return sum(e.ends_inside for e in self.best_episodes)


def run_results(path: str | Path) -> RunResults:
    """Read one run's bag (a run directory or any bag of it); ResultsError if it holds no run."""
    try:
        bag = open_bag(path)
        infos = bag.decoded(topic_names.RUN_INFO)
        stats = bag.decoded(topic_names.GENERATION_STATS)
        individuals = bag.decoded(topic_names.INDIVIDUALS)
    except (BagError, OSError) as exc:
        raise ResultsError(f'{path}: {exc}') from None
    if not infos or not stats:
        raise ResultsError(f'{path}: no run info or no complete generation in the bag')
    info = infos[0]
    try:
        ga = json.loads(info['ga_params_json'])
        task_params = get_task(info['task']).params_type.recorded(json.loads(info['task_params_json']))
        goal_radius = float(task_params['goal_radius'])
        seed, generations = int(ga['seed']), int(ga.get('generations', 0))
    except (ValueError, KeyError, TypeError) as exc:
        raise ResultsError(f'{path}: run info does not hold the run parameters ({exc})') from None
    by_generation = {int(s['generation']): s for s in stats}  # a resumed run's record holds each once; keep the last
    count = 0
    while count in by_generation:
        count += 1
    last = by_generation[count - 1]
    usable = [i for i in individuals if int(i['generation']) < count and math.isfinite(i['fitness'])]
    if not usable:
        raise ResultsError(f'{path}: no usable individual in the bag')
    best = max(usable, key=lambda i: (i['fitness'], -int(i['generation']), -int(i['index'])))  # earliest of ties
    episodes = tuple(
        EpisodeOutcome(
            int(e['episode']),
            float(e['e1']),
            float(e['e2']),
            int(e['delivery_frame']) >= 0,
            float(e['final_distance']) <= goal_radius,
            {name: int(e[name]) for name in BEHAVIOURS} if all(name in e for name in BEHAVIOURS) else None,
        )
        for e in best['episodes']
    )
    return RunResults(
        name=Path(path).name,
        task=str(info['task']),
        agents=int(info['agents']),
        seed=seed,
        planned_generations=generations or count,
        best_curve=tuple(float(by_generation[g]['best']) for g in range(count)),
        evaluations=int(last['evaluations']),
        simulations=int(last['simulations']),
        log2_search_space=float(last['log2_search_space']),
        elapsed_s=float(last['elapsed_s']),
        best_generation=int(best['generation']),
        best_index=int(best['index']),
        best_fitness=float(best['fitness']),
        best_episodes=episodes,
        task_params=task_params,
    )


@dataclass(frozen=True)
class ConditionResults:
    """Every run of one condition (task, agents, task parameters), seed by seed."""

    task: str
    agents: int
    runs: tuple[RunResults, ...]
    changed: dict[str, Any]  # the task parameters these runs set otherwise than the task's defaults

    @property
    def base_label(self) -> str:
        """How the paper names the condition (task and agents)."""
        if self.task == 'hand':
            hands = self.agents // 2
            return f'hand, {hands} hand{"s" if hands != 1 else ""} ({self.agents} fingertips)'
        return f'{self.task}, {self.agents} robots'

    @property
    def reading(self) -> str:
        """What the condition changes ('' for the defaults)."""
        return ', '.join(f'{k} {json.dumps(v)}' for k, v in self.changed.items())

    @property
    def label(self) -> str:
        """How the paper names the condition, and what it changes."""
        return self.base_label + (f', {self.reading}' if self.changed else '')

    @property
    def key(self) -> str:
        """A file-name-safe name: the runs' names without the seed."""
        return self.runs[0].name.rsplit('-s', 1)[0]

    def final(self) -> list[float]:
        """Each seed's final best fitness."""
        return [r.final_best for r in self.runs]

    def summary(self) -> dict[str, float]:
        """Mean, std (sample; 0 for one seed), min and max of the final best fitness over seeds."""
        values = self.final()
        return {
            'mean': statistics.fmean(values),
            'std': statistics.stdev(values) if len(values) > 1 else 0.0,
            'min': min(values),
            'max': max(values),
        }

    def curve_band(self) -> tuple[list[float], list[float], list[float]]:
        """Per generation over the seeds (up to the shortest run): mean, min and max of the best fitness."""
        length = min(len(r.best_curve) for r in self.runs)
        columns = [[r.best_curve[g] for r in self.runs] for g in range(length)]
        return [statistics.fmean(c) for c in columns], [min(c) for c in columns], [max(c) for c in columns]

    def best_run(self) -> RunResults:
        """The seed whose best individual is fittest (lowest seed of ties)."""
        return max(self.runs, key=lambda r: (r.best_fitness, -r.seed))

    def deliveries_per_episode(self) -> list[int]:
        """For each episode, in how many seeds the best table's object ends inside the goal."""
        count: dict[int, int] = defaultdict(int)
        for r in self.runs:
            for e in r.best_episodes:
                count[e.episode] += e.ends_inside
        episodes = sorted({e.episode for r in self.runs for e in r.best_episodes})
        return [count[e] for e in episodes]


def changed_params(task: str, params: dict[str, Any]) -> dict[str, Any]:
    """The parameters (by name, sorted) whose values differ from the task's defaults."""
    try:
        defaults = json.loads(json.dumps(get_task(task).params({}).to_dict()))
    except ValueError:
        return {}
    same = [
        k for k, v in params.items() if json.dumps(v, sort_keys=True) == json.dumps(defaults.get(k), sort_keys=True)
    ]
    return {k: v for k, v in sorted(params.items()) if k not in same}


def group_by_condition(runs: Sequence[RunResults]) -> list[ConditionResults]:
    """Runs grouped by (task, agents, task parameters), the defaults first, seeds ascending."""
    groups: dict[tuple[str, int, str], list[RunResults]] = defaultdict(list)
    for r in runs:
        changed = changed_params(r.task, r.task_params)
        groups[r.task, r.agents, json.dumps(changed, sort_keys=True)].append(r)
    return [
        ConditionResults(task, agents, tuple(sorted(rs, key=lambda r: r.seed)), json.loads(changed))
        for (task, agents, changed), rs in sorted(groups.items(), key=lambda kv: (kv[0][0], kv[0][2] != '{}', kv[0]))
    ]


def decrease_percent(fewer: ConditionResults, more: ConditionResults) -> float:
    """How much lower the mean final best fitness of ``more`` agents is than of ``fewer``, in % of ``fewer``."""
    base = fewer.summary()['mean']
    return 100.0 * (base - more.summary()['mean']) / base if base else math.nan


def early_share(condition: ConditionResults) -> float:
    """Share of the mean curve's rise (generation 0 to the end) reached in the first quarter of the generations."""
    mean, _, _ = condition.curve_band()
    rise = mean[-1] - mean[0]
    if rise <= 0 or len(mean) < 4:
        return math.nan
    return (mean[len(mean) // 4] - mean[0]) / rise
