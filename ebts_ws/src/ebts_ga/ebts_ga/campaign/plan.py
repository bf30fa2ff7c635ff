"""An experiment campaign, without ROS: conditions x seeds, its directory, and how far each of its runs got.

``<campaign dir>/``

* ``campaign.json``: the plan, written once (conditions, seeds, generations,
  the coordinator parameters every run shares);
* ``campaign_log.jsonl``: one line per event (a session starts or stops, a
  run starts, ends, fails), appended, with wall-clock time;
* ``runs/<task>-<agents>a-s<seed>/``: one ordinary run directory per
  condition and seed (ebts_ga.run.store), so every tool that reads a run
  reads these;
* ``logs/``: each coordinator session's and each worker's output.

Where a run stands is read from its own directory, not kept apart: a run is
finished when its checkpoint holds its last generation. A campaign that was
stopped, however it was, continues where its runs stopped.
"""

from __future__ import annotations

import json
import re
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..core import get_task
from ..core.atomic_write import write_atomic
from ..core.typed_values import json_object

CAMPAIGN_FILE = 'campaign.json'
LOG_FILE = 'campaign_log.jsonl'
CAMPAIGN_VERSION = 1
# Coordinator parameters a campaign sets itself: a shared one would break the campaign's layout.
RESERVED = frozenset({'task', 'agents', 'seed', 'generations', 'run_id', 'output_dir', 'resume', 'workers'})
_CONDITION = re.compile(r'^([a-z_]+):([0-9]+)(?:@([A-Za-z0-9_]+))?$')


class CampaignError(ValueError):
    """A campaign cannot be planned, read or continued; the message says why."""


@dataclass(frozen=True, order=True)
class Condition:
    """One experimental condition: a task, its number of agents and a variant of its parameters ('' = none)."""

    task: str
    agents: int
    variant: str = ''  # a name of the plan's ``variants``: task parameters this condition changes

    @classmethod
    def parse(cls, text: str) -> 'Condition':
        """``task:agents`` or ``task:agents@variant``, e.g. ``collective:2@diagonal``; CampaignError if malformed."""
        match = _CONDITION.match(text.strip())
        if match is None:
            raise CampaignError(f'condition {text!r} is not task:agents or task:agents@variant (e.g. collective:2)')
        task, agents, variant = match.group(1), int(match.group(2)), match.group(3) or ''
        try:
            get_task(task).params({}).check_agents(agents)
        except (KeyError, ValueError) as exc:
            raise CampaignError(f'condition {text!r}: {exc}') from None
        return cls(task, agents, variant)

    def __str__(self) -> str:
        return f'{self.task}:{self.agents}' + (f'@{self.variant}' if self.variant else '')


def parse_seeds(text: str) -> list[int]:
    """``1-5``, ``1,3,7`` or a mix (``1-3,9``) -> sorted distinct seeds >= 0; CampaignError otherwise."""
    seeds: set[int] = set()
    for part in text.split(','):
        part = part.strip()
        try:
            if '-' in part:
                first, last = (int(x) for x in part.split('-', 1))
                if first > last:
                    raise ValueError
                seeds.update(range(first, last + 1))
            else:
                seeds.add(int(part))
        except ValueError:
            raise CampaignError(f'seeds {text!r}: {part!r} is not a seed or a range a-b (a <= b)') from None
    if not seeds or min(seeds) < 0:
        raise CampaignError(f'seeds {text!r}: give seeds >= 0, e.g. 1-5')
    return sorted(seeds)


@dataclass(frozen=True)
class CampaignSpec:
    """What a campaign runs: every condition with every seed, the same coordinator parameters for each."""

    conditions: tuple[Condition, ...]
    seeds: tuple[int, ...]
    generations: int = 0  # 0: each task's paper value
    parameters: Mapping[str, str] = field(default_factory=dict)  # other coordinator parameters, as -p key:=value
    variants: Mapping[str, str] = field(default_factory=dict)  # name -> task_params (a JSON object) it changes

    def __post_init__(self) -> None:
        if not self.conditions:
            raise CampaignError('a campaign needs at least one condition')
        if len(set(self.conditions)) != len(self.conditions):
            raise CampaignError('a condition is given twice')
        if self.generations < 0:
            raise CampaignError(f'generations must be >= 0 (0 = the paper value), got {self.generations}')
        taken = sorted(RESERVED & set(self.parameters))
        if taken:
            raise CampaignError(f'{", ".join(taken)}: set by the campaign itself, not as a shared parameter')
        unused = sorted(set(self.variants) - {c.variant for c in self.conditions})
        if unused:
            raise CampaignError(f'variant {unused[0]!r} is defined but no condition uses it')
        for c in self.conditions:
            try:
                get_task(c.task).checked_params(c.agents, self.task_params(c))
            except ValueError as exc:  # CampaignError from task_params too
                raise CampaignError(f'condition {c}: {exc}') from None

    def task_params(self, condition: Condition) -> dict[str, Any]:
        """The task parameters a condition's runs override: the shared ``task_params``, then its variant's."""
        merged: dict[str, Any] = {}
        texts = [('--set task_params', self.parameters.get('task_params', ''))]
        if condition.variant:
            if condition.variant not in self.variants:
                raise CampaignError(f'variant {condition.variant!r} is not defined (--variant NAME=JSON)')
            texts.append((f'variant {condition.variant}', self.variants[condition.variant]))
        for where, text in texts:
            try:
                merged.update(json_object(where, text))
            except ValueError as exc:
                raise CampaignError(str(exc)) from None
        return merged

    def runs(self) -> list['PlannedRun']:
        """Every run of the campaign, seed by seed, each seed's conditions in turn (the order they start in).

        Seed-major, so that a campaign stopped part-way has compared every condition on its first seeds.
        """
        return [PlannedRun(c, s) for s in self.seeds for c in self.conditions]

    def to_dict(self) -> dict[str, Any]:
        """The plain-data form (``campaign.json``)."""
        return {
            'campaign_version': CAMPAIGN_VERSION,
            'conditions': [str(c) for c in self.conditions],
            'seeds': list(self.seeds),
            'generations': self.generations,
            'parameters': dict(self.parameters),
            'variants': dict(self.variants),
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> 'CampaignSpec':
        """Inverse of ``to_dict``, checked."""
        try:
            if data['campaign_version'] != CAMPAIGN_VERSION:
                raise CampaignError(f'campaign version {data["campaign_version"]!r} is not {CAMPAIGN_VERSION}')
            return cls(
                tuple(Condition.parse(str(c)) for c in data['conditions']),
                tuple(int(s) for s in data['seeds']),
                int(data['generations']),
                {str(k): str(v) for k, v in dict(data['parameters']).items()},
                {str(k): str(v) for k, v in dict(data.get('variants', {})).items()},
            )
        except (KeyError, TypeError, AttributeError) as exc:
            raise CampaignError(f'{CAMPAIGN_FILE} lacks or mangles {exc}') from None


def read_plan(directory: Path) -> CampaignSpec | None:
    """The plan in ``directory``/campaign.json (None when there is none); CampaignError when it is damaged."""
    path = directory / CAMPAIGN_FILE
    try:
        text = path.read_text()
    except FileNotFoundError:
        return None
    except OSError as exc:
        raise CampaignError(f'{path}: {exc.strerror}') from None
    try:
        return CampaignSpec.from_dict(json.loads(text))
    except ValueError as exc:  # json.JSONDecodeError or CampaignError
        raise CampaignError(f'{path} is damaged: {exc}') from None


@dataclass(frozen=True)
class PlannedRun:
    """One condition with one seed."""

    condition: Condition
    seed: int

    @property
    def name(self) -> str:
        """Its run id and directory name: ``<task>-<agents>a[-<variant>]-s<seed>``."""
        c = self.condition
        return f'{c.task}-{c.agents}a' + (f'-{c.variant}' if c.variant else '') + f'-s{self.seed}'

    def generations(self, spec: CampaignSpec) -> int:
        """Its number of generations (the task's paper value where the plan says 0)."""
        return spec.generations or get_task(self.condition.task).paper_generations

    def coordinator_parameters(self, spec: CampaignSpec) -> dict[str, str]:
        """The parameters of a new run of this condition and seed (besides where it goes)."""
        overrides = spec.task_params(self.condition)
        return {
            **spec.parameters,
            **({'task_params': json.dumps(overrides, sort_keys=True)} if overrides else {}),
            'task': self.condition.task,
            'agents': str(self.condition.agents),
            'seed': str(self.seed),
            'generations': str(spec.generations),
            'run_id': self.name,
        }


@dataclass(frozen=True)
class RunProgress:
    """How far a run directory got: generations complete of its total, or why its files cannot be read."""

    done: int
    total: int
    started: bool  # the run has a directory with its configuration (it is continued, not created)
    damaged: str = ''  # why run.json or checkpoint.json cannot be read ('' if they can)
    outputs: bool = False  # its coordinator wrote the outputs (history.csv...) on its way out

    @property
    def finished(self) -> bool:
        """Whether every generation is complete and the outputs are written.

        A kill can come between the two; resuming such a run only writes the outputs.
        """
        return self.started and not self.damaged and self.done >= self.total and self.outputs


def run_progress(directory: Path, planned: int) -> RunProgress:
    """Read a run directory's configuration and checkpoint (``planned``: its generations if it has none)."""
    config_path = directory / 'run.json'
    if not config_path.exists():
        return RunProgress(0, planned, started=False)
    try:
        total = int(json.loads(config_path.read_text())['generations'])
        checkpoint = directory / 'checkpoint.json'
        done = int(json.loads(checkpoint.read_text())['ga']['generation']) + 1 if checkpoint.exists() else 0
    except (OSError, ValueError, KeyError, TypeError) as exc:
        return RunProgress(0, planned, started=True, damaged=f'run.json or checkpoint.json is damaged ({exc})')
    return RunProgress(max(done, 0), total, started=True, outputs=(directory / 'history.csv').exists())


class Campaign:
    """A campaign directory: its plan, its log and its runs' directories."""

    def __init__(self, directory: Path, spec: CampaignSpec):
        self.directory = directory
        self.spec = spec

    @classmethod
    def open(cls, directory: str | Path, spec: CampaignSpec | None) -> 'Campaign':
        """Create the campaign (``spec`` given, new directory) or continue it (the same plan, or none given)."""
        directory = Path(directory)
        path = directory / CAMPAIGN_FILE
        recorded = read_plan(directory)
        if recorded is not None:
            if spec is not None and spec != recorded:
                raise CampaignError(
                    f'{directory} is a campaign of another plan ({json.dumps(recorded.to_dict())}); '
                    'give no plan to continue it, or another directory'
                )
            return cls(directory, recorded)
        if spec is None:
            raise CampaignError(f'{directory} is not a campaign (no {CAMPAIGN_FILE}); give conditions and seeds')
        if directory.exists() and any(directory.iterdir()):
            raise CampaignError(f'{directory} exists and is not empty; give a new directory for a new campaign')
        (directory / 'runs').mkdir(parents=True, exist_ok=True)
        write_atomic(path, json.dumps(spec.to_dict(), indent=1) + '\n', durable=True)
        return cls(directory, spec)

    @property
    def runs_dir(self) -> Path:
        """Where the run directories are (the runs' ``output_dir``)."""
        return self.directory / 'runs'

    @property
    def logs_dir(self) -> Path:
        """Where the coordinators' and workers' output goes."""
        return self.directory / 'logs'

    def run_dir(self, run: PlannedRun) -> Path:
        """The directory of one run."""
        return self.runs_dir / run.name

    def progress(self) -> dict[str, RunProgress]:
        """Each run's progress by name, in plan order."""
        return {run.name: run_progress(self.run_dir(run), run.generations(self.spec)) for run in self.spec.runs()}

    def log(self, event: str, **fields: Any) -> None:
        """Append one event to the campaign log."""
        line = json.dumps({'time': time.time(), 'event': event, **fields}, sort_keys=True)
        with open(self.directory / LOG_FILE, 'a', encoding='utf-8') as out:
            out.write(line + '\n')

    def events(self) -> list[dict[str, Any]]:
        """The campaign log's events (a line cut by a kill is left out)."""
        path = self.directory / LOG_FILE
        if not path.exists():
            return []
        out = []
        for line in path.read_text(encoding='utf-8').splitlines():
            try:
                out.append(json.loads(line))
            except ValueError:
                continue
        return out


def _pairs(option: str, items: Sequence[str]) -> dict[str, str]:
    out = {}
    for item in items:
        key, sep, value = item.partition('=')
        if not sep or not key.strip():
            raise CampaignError(f'{option} {item!r} is not key=value')
        out[key.strip()] = value
    return out


def plan_from_arguments(
    conditions: Sequence[str], seeds: str, generations: int, sets: Sequence[str], variants: Sequence[str] = ()
) -> CampaignSpec:
    """A plan from command-line text: conditions, a seed list, ``key=value`` parameters, ``name=JSON`` variants."""
    return CampaignSpec(
        tuple(Condition.parse(c) for c in conditions),
        tuple(parse_seeds(seeds)),
        generations,
        _pairs('--set', sets),
        _pairs('--variant', variants),
    )
