"""The report of a campaign: the paper's figures and tables made from the runs' bags, as markdown with PNGs.

* ``fitness_<task>.png``: maximum fitness against generation, the mean over
  seeds with the min-max band, one curve per agent count (Fig. 10, Fig. 12);
* ``strips/<task>-<agents>a/``: the condition's best table on several
  episodes, re-simulated from the bag by ``ebts_sim replay`` (Fig. 11), when
  ebts_sim is installed here (the report says so when it is not); only the
  PNG strips are kept (``ebts_sim replay`` gives the GIFs and world bags);
* the markdown: final maximum fitness over seeds, the decrease from 2 to 4
  agents, deliveries per episode, trials against the search space, the
  paper's claims beside ours, and, where a task was run under several
  readings of a lost number (variants), which of them give the paper's
  claims and which comes closest to its figures.
"""

from __future__ import annotations

import json
import math
import os
import statistics
import textwrap
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use('Agg')  # files only
import matplotlib.pyplot as plt  # noqa: E402

from ..child_processes import ExecutableNotFoundError, installed_executable, run_child  # noqa: E402
from ..core.tasks import BEHAVIOURS  # noqa: E402
from ..core.tasks.readings import READINGS as STRUCTURAL_READINGS  # noqa: E402
from .claims import DIFFERS, MATCHES, NOT_MEASURED, PAPER_DECREASE, fmt, paper_claims, rank_test  # noqa: E402
from .results import (  # noqa: E402
    ConditionResults,
    RunResults,
    decrease_percent,
    early_share,
)

STRIP_EPISODES = (0, 2, 4, 6)
READINGS = {
    'collective': (
        'robot_radius',
        'wheel_speeds',
        'ir_range',
        'photo_range',
        'object_radius',
        'object_mass',
        'object_damping',
        'goal_radius',
        'start_offset',
        'start_spots',
        'scoring',
    ),
    'hand': (
        'link_lengths',
        'fingertip_speed',
        'object_radius',
        'object_mass',
        'contact_friction',
        'goal_radius',
        'scoring',
    ),
}

DIFFERENCES = (
    'K2 (the paper\'s "K = 2 6 and 16" is unreadable; 2,000 and 1,600 here): it weighs a delivery\'s speed, so it '
    'moves every fitness that delivers, and how much more a delivery is worth than getting close;',
    'the 2-robot start spots (No.1 and No.2, both on the left, here: the goals on the right are far from both; '
    '`start_spots`), and the robots\' size and wheel speeds: how far a team gets in 180 frames;',
    'the sensor ranges (IR 60 px beyond the rim, light 500 px): what a robot can tell apart, so which tables exist;',
    'the object\'s mass and damping: whether one robot can push it alone, and whether it coasts out of the goal;',
    'the goal radius (40 px): how close counts as delivered;',
    '`d_min` and K1 (10 px and 1,000): E1 reaches 100 only within 10 px of the goal\'s centre, so an object that '
    'ends inside the goal off its centre scores less, and a table that delivers from every start can stay below 250 '
    '(the paper\'s "over 25[0] completes the task" and "one hundred points for one goal" fit together only if '
    'deliveries end near the centre, or with another reading of these three);',
    'the hand\'s layout (link lengths, mounts, start angles, object size and friction): which starts the fingertips '
    'can reach at all.',
)


@dataclass(frozen=True)
class Strip:
    """Pictures of one condition's best table, or why there are none."""

    condition: ConditionResults
    run: RunResults
    pictures: tuple[Path, ...]
    note: str


def plot_condition_curves(task: str, conditions: Sequence[ConditionResults], path: Path) -> Path:
    """Mean maximum fitness against generation with the min-max band over seeds, one curve per condition.

    The readings other than the defaults go in the title (they can be long: a hand layout), the
    legend names task and agents.
    """
    fig, ax = plt.subplots(figsize=(7, 4.2), dpi=110)
    palette = ('tab:blue', 'tab:red', 'tab:green', 'tab:purple')
    for i, condition in enumerate(conditions):
        color = palette[i % len(palette)]
        mean, low, high = condition.curve_band()
        generations = range(len(mean))
        seeds = len(condition.runs)
        name = condition.base_label + ('' if condition.changed else ' (defaults)')
        ax.plot(generations, mean, color=color, lw=1.8, label=f'{name}: mean of {seeds} seeds')
        ax.fill_between(generations, low, high, color=color, alpha=0.18, label=f'{name}: min-max')
    ax.set_xlabel('generation')
    ax.set_ylabel('maximum fitness (sum of E1 + E2 over 8 episodes)')
    title = f'{task}: maximum fitness over generations (paper Fig. {10 if task == "collective" else 12})'
    readings = sorted({c.reading for c in conditions if c.changed})
    if readings:
        title += '\n' + '\n'.join(textwrap.fill(r, 90) for r in readings)
    ax.set_title(title, fontsize=10 if readings else None)
    ax.grid(alpha=0.3)
    ax.legend(loc='lower right', fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def replay_strips(
    conditions: Sequence[ConditionResults], run_dir: Callable[[RunResults], Path], out: Path
) -> list[Strip]:
    """Each condition's best run's best individual, re-simulated on STRIP_EPISODES by ``ebts_sim replay``."""
    try:
        executable = installed_executable('ebts_sim', 'replay')
    except ExecutableNotFoundError as exc:
        return [Strip(c, c.best_run(), (), f'no pictures: {exc}') for c in conditions]
    strips = []
    for c in conditions:
        best = c.best_run()
        target = out / 'strips' / c.key
        for stale in target.glob('g*_i*_episode*.png'):  # an earlier report's best: not this one's
            stale.unlink()
        argv = [executable, str(run_dir(best)), '--generation', str(best.best_generation)]
        argv += ['--index', str(best.best_index), '--output-dir', str(target), '--no-gif', '--no-world']
        for e in STRIP_EPISODES:
            argv += ['--episode', str(e)]
        done = run_child(argv, timeout=1800)  # the strips only: replay makes the rest on demand
        pictures = tuple(sorted(target.glob(f'g{best.best_generation}_i{best.best_index}_episode*.png')))
        if done.returncode == 0:
            note = 'replayed; identical to the record'
        else:
            lines = (done.stderr or done.stdout).strip().splitlines()
            note = f'replay ended with status {done.returncode}: {lines[-1] if lines else "no output"}'
        strips.append(Strip(c, best, pictures, note))
    return strips


def _signed(x: float) -> str:
    return 'n/a' if not math.isfinite(x) else f'{x:+,.1f}'


AGENT_SPECIFIC = ('start_spots',)  # parameters that only fit one number of agents


def _pairs(conditions: Sequence[ConditionResults]) -> list[tuple[ConditionResults, ConditionResults]]:
    """(2 agents, 4 agents) of one task whose parameters agree, those that fit one agent count aside."""

    def common(c: ConditionResults) -> dict[str, object]:
        return {k: v for k, v in c.changed.items() if k not in AGENT_SPECIFIC}

    return [
        (two, four)
        for two in conditions
        for four in conditions
        if two.task == four.task and (two.agents, four.agents) == (2, 4) and common(two) == common(four)
    ]


def markdown(
    title: str,
    conditions: Sequence[ConditionResults],
    figures: dict[str, list[Path]],
    strips: Sequence[Strip],
    unfinished: Sequence[str],
    readings: dict[str, dict[str, object]],
    base: Path,
    intro: Sequence[str] = (),
) -> str:
    """The report's markdown (picture paths relative to ``base``, the markdown's folder).

    ``intro``: lines after the title (what the campaign planned).
    """

    def rel(p: Path) -> str:
        return os.path.relpath(p.resolve(), base.resolve())

    lines = [f'# {title}', '', *intro]
    lines += [
        'Made by `ros2 run ebts_ga report` from the runs\' bags alone. Fitness is the sum of E1 + E2 over the',
        "8 episodes; \"maximum fitness\" is a generation's best. Spread over seeds: sample standard deviation.",
        '',
    ]
    if unfinished:
        lines += [f'Left out, not finished: {", ".join(unfinished)}.', '']
    lines += ['## Final maximum fitness', '']
    lines += [
        '| condition | seeds | generations | mean | std | min | max | per seed |',
        '|---|---|---|---|---|---|---|---|',
    ]
    for c in conditions:
        final = c.summary()
        per_seed = ', '.join(f's{r.seed} {fmt(r.final_best)}' for r in c.runs)
        gens = sorted({len(r.best_curve) for r in c.runs})
        lines.append(
            f'| {c.label} | {len(c.runs)} | {", ".join(map(str, gens))} | {fmt(final["mean"])} '
            f'| {fmt(final["std"])} | {fmt(final["min"])} | {fmt(final["max"])} | {per_seed} |'
        )
    lines.append('')
    for task, paths in figures.items():
        for path in paths:
            lines += [f'![{task}: maximum fitness against generation]({rel(path)})', '']
    pairs = _pairs(conditions)
    if pairs:
        lines += ['## 4 agents against 2', '']
        lines += [
            'Mean final maximum fitness; the test: exact two-sided Mann-Whitney U over the seeds (U of the 2 agents;',
            'every split of the pooled finals, so ties are exact; scipy).',
            '',
            '| 2 agents | 4 agents | mean final, 2 | mean final, 4 | 4 against 2 | U, p | paper |',
            '|---|---|---|---|---|---|---|',
        ]
        for two, four in pairs:
            d = decrease_percent(two, four)
            test = rank_test(two.final(), four.final())
            lines.append(
                f'| {two.label} | {four.label} | {fmt(two.summary()["mean"])} | {fmt(four.summary()["mean"])} '
                f'| {_signed(-d)} % | {test.u:g}, {fmt(test.p, 4)} '
                f'| about -{PAPER_DECREASE.get(two.task, math.nan):.0f} % |'
            )
        lines.append('')
    lines += ['## Deliveries', '']
    lines += [
        "The best table of each seed (its best individual over the run), per episode: in how many seeds the object",
        'ends inside the goal area.',
        '',
    ]
    width = max((len(c.deliveries_per_episode()) for c in conditions), default=0)
    lines += ['| condition | ' + ' | '.join(f'ep {e}' for e in range(width)) + ' | per seed (of 8) |']
    lines += ['|---|' + '---|' * width + '---|']
    for c in conditions:
        cells = ' | '.join(f'{n}/{len(c.runs)}' for n in c.deliveries_per_episode())
        per_seed = ', '.join(f's{r.seed} {r.deliveries}' for r in c.runs)
        lines.append(f'| {c.label} | {cells} | {per_seed} |')
    lines.append('')
    lines += ['## Trials against the search space', '']
    lines += [
        '| condition | trials per run | simulated | search space | trials / space | wall time per run |',
        '|---|---|---|---|---|---|',
    ]
    for c in conditions:
        r = c.runs[0]
        trials = sorted({x.evaluations for x in c.runs})
        sims = sum(x.simulations for x in c.runs) / len(c.runs)
        wall = sum(x.elapsed_s for x in c.runs) / len(c.runs)
        share = math.log2(max(trials)) - r.log2_search_space
        lines.append(
            f'| {c.label} | {", ".join(f"{t:,}" for t in trials)} | {sims:,.0f} (mean) | 2^{r.log2_search_space:.0f} '
            f'| 2^{share:.1f} | {wall:,.0f} s (mean) |'
        )
    lines.append('')
    if strips:
        lines += ['## The best tables at work (Fig. 11)', '']
        for s in strips:
            lines.append(
                f'{s.condition.label}: seed {s.run.seed}, generation {s.run.best_generation}, individual '
                f'{s.run.best_index}, fitness {fmt(s.run.best_fitness)} ({s.note}).'
            )
            lines.append('')
            lines += [f'![{s.condition.label}, {p.stem}]({rel(p)})' for p in s.pictures]
            lines.append('')
    lines += behaviour(conditions)
    lines += claims(conditions)
    lines += sensitivity(conditions)
    lines += model_readings(conditions)
    if readings:
        lines += ['## Readings of lost numbers in these runs', '']
        lines += [
            'The paper lost every 0 digit (docs/design.md, section 2); these are the values the runs used, from their',
            'run info (of the runs that keep the defaults, where a campaign also has variants).',
            '',
        ]
        for task, values in readings.items():
            lines += [f'- {task}: ' + ', '.join(f'`{k}` {json.dumps(v)}' for k, v in values.items())]
        lines += ['', 'Where these runs differ from the paper, these readings could explain it:', '']
        lines += [f'- {why}' for why in DIFFERENCES]
        lines.append('')
    return '\n'.join(lines)


def behaviour(conditions: Sequence[ConditionResults]) -> list[str]:
    """The "Behaviour" section: what the best tables do that the paper describes, from the episode records.

    Only conditions whose every run recorded the counts (bags from before them have none).
    """
    counted = [c for c in conditions if all(e.behaviour is not None for r in c.runs for e in r.best_episodes)]
    if not counted:
        return []
    out = ['## Behaviour of the best tables', '']
    out += [
        'The best table of each seed, over its episodes, as its episode records count it: robot contact, frames',
        'ending with two robots touching; obstruction, robot-frames in which another robot was in the way of a',
        "robot's move; grasp, frames in which two or more fingertips touch the object from opposite sides",
        "(contact normals more than 90 degrees apart). Episodes: how many of all the seeds' episodes show it.",
        '',
        '| condition | episodes | with robot contact | contact frames per episode | obstruction per episode '
        '| with a grasp | grasp frames per episode | per seed: episodes with contact / with a grasp |',
        '|---|---|---|---|---|---|---|---|',
    ]
    for c in counted:
        episodes = [e.behaviour for r in c.runs for e in r.best_episodes if e.behaviour is not None]

        mean = {n: fmt(statistics.fmean(b[n] for b in episodes)) for n in BEHAVIOURS}
        showing = {n: sum(b[n] > 0 for b in episodes) for n in BEHAVIOURS}
        per_seed = ', '.join(
            f's{r.seed} {sum(e.behaviour["robot_contact_frames"] > 0 for e in r.best_episodes if e.behaviour)}'
            f'/{sum(e.behaviour["grasp_frames"] > 0 for e in r.best_episodes if e.behaviour)}'
            for r in c.runs
        )
        out.append(
            f'| {c.label} | {len(episodes)} | {showing["robot_contact_frames"]} | {mean["robot_contact_frames"]} '
            f'| {mean["obstruction_frames"]} | {showing["grasp_frames"]} | {mean["grasp_frames"]} | {per_seed} |'
        )
    out.append('')
    return out


def model_readings(conditions: Sequence[ConditionResults]) -> list[str]:
    """The "Readings" section: each structural reading of a task in the report, the paper's words, the runs' values."""
    tasks = {c.task for c in conditions}
    chosen = [r for r in STRUCTURAL_READINGS if r.task in tasks]
    if not chosen:
        return []
    out = ['## Readings', '']
    out += [
        'How each task model works where the paper says it in words, not in numbers: the values of each reading,',
        'the words it rests on, the default they choose (chosen from the text before any outcome was looked at)',
        'and the value each condition ran under (from its run info; a run recorded before the reading existed',
        'ran under its first value).',
        '',
    ]
    for r in chosen:
        used = [f'{c.label} {json.dumps(c.runs[0].task_params.get(r.name))}' for c in conditions if c.task == r.task]
        out += [f'### {r.task}: `{r.name}`', '']
        out += [f'- `{value}`{" (default)" if value == r.default else ""}: {what}' for value, what in r.values.items()]
        out += ['- the paper: ' + '; '.join(f'"{quote}"' for quote in r.paper)]
        out += [f'- why the default: {r.why}', f'- these runs: {", ".join(used)}', '']
    return out


def run_readings(conditions: Sequence[ConditionResults]) -> dict[str, dict[str, object]]:
    """Per task, the values of its READINGS the runs used: those of the runs that keep the defaults, where any do.

    A variant's values stand for its task only when no run of that task keeps the defaults (the variants'
    own values are in their condition labels).
    """
    readings: dict[str, dict[str, object]] = {}
    for c in sorted(conditions, key=lambda c: bool(c.changed)):  # stable: the defaults first
        params = c.runs[0].task_params
        readings.setdefault(c.task, {k: params[k] for k in READINGS.get(c.task, ()) if k in params})
    return readings


def claims(conditions: Sequence[ConditionResults]) -> list[str]:
    """The "claims" section: each of the paper's claims, what these runs measured, and the verdict."""
    found = paper_claims(conditions)
    if not found:
        return []
    out = ['## The paper\'s claims and these runs', '']
    out += [
        'Each claim of the paper\'s results and conclusion, in its words (lost 0 digits in brackets), with what these',
        'runs measured and a verdict by a rule taken from its words (`ebts_ga/campaign/claims.py` gives each',
        "rule and threshold). The runs that keep the task defaults stand for the paper's.",
        '',
        '| the paper | these runs | verdict |',
        '|---|---|---|',
    ]
    out += [f'| {c.paper} | {c.measured} | {c.verdict} |' for c in found]
    counts = {v: sum(c.verdict == v for c in found) for v in (MATCHES, DIFFERS, NOT_MEASURED)}
    out += ['', ', '.join(f'{n} {v}' for v, n in counts.items()) + f' of {len(found)} claims.', '']
    return out


def _reading(two: ConditionResults, four: ConditionResults) -> str:
    """What a 2-against-4 pair reads otherwise than the defaults ('the defaults' when nothing)."""
    parts = [f'`{k}` {json.dumps(v)}' for k, v in four.changed.items()]
    parts += [f'`{k}` {json.dumps(v)} (2 agents)' for k, v in two.changed.items() if k not in four.changed]
    return ', '.join(parts) or 'the defaults'


def sensitivity(conditions: Sequence[ConditionResults]) -> list[str]:
    """Per task with several readings (2-against-4 pairs): which of them give the paper's qualitative claims.

    The claims: 4 agents score below 2 (by about PAPER_DECREASE), and the curve rises faster at first.
    Empty when no task has more than one pair.
    """
    out: list[str] = []
    for task in sorted({c.task for c in conditions}):
        pairs = [(two, four) for two, four in _pairs(conditions) if two.task == task]
        if len(pairs) < 2:
            continue
        paper = -PAPER_DECREASE.get(task, math.nan)
        if not out:
            out += ['## Which reading decides the paper\'s claims', '']
            out += [
                'Each reading of a lost number against the others, 2 agents against 4 under the same reading. The',
                'paper: 4 agents score below 2, and fitness rises faster at first (first quarter: share of the mean',
                "curve's rise reached in the first quarter of the generations).",
                '',
            ]
        out += [f'### {task}', '']
        out += [
            '| reading | seeds (2, 4) | mean final, 2 | mean final, 4 | 4 against 2 | 2 beat 4 | first quarter (2, 4) |'
        ]
        out += ['|---|---|---|---|---|---|---|']
        changes = []
        for two, four in pairs:
            change = -decrease_percent(two, four)
            reading, mean_two, mean_four = _reading(two, four), two.summary()['mean'], four.summary()['mean']
            changes.append((abs(change - paper), reading, change))
            out.append(
                f'| {reading} | {len(two.runs)}, {len(four.runs)} | {fmt(mean_two)} '
                f'| {fmt(mean_four)} | {_signed(change)} % | {"yes" if mean_two > mean_four else "no"} '
                f'| {fmt(100 * early_share(two), 0)} %, {fmt(100 * early_share(four), 0)} % |'
            )
        agree = [r for (_, r, change) in changes if change < 0]
        _, closest, change = min(changes, key=lambda x: (math.isnan(x[0]), x[0]))
        out += [
            '',
            f'Readings under which 2 agents beat 4, as in the paper: {"; ".join(agree) if agree else "none"}.',
            f'Closest to the paper\'s about {_signed(paper)} %: {closest} ({_signed(change)} %).',
            '',
        ]
    return out


def figure_groups(conditions: Sequence[ConditionResults]) -> dict[str, list[list[ConditionResults]]]:
    """Per task, the conditions drawn together: the defaults first, then each other reading's 2 against 4.

    A reading with no partner (one agent count only) is drawn alone, so every condition is in a figure.
    """
    groups: dict[str, list[list[ConditionResults]]] = {}
    for task in sorted({c.task for c in conditions}):
        mine = [c for c in conditions if c.task == task]
        defaults = [c for c in mine if not c.changed]
        drawn = [list(pair) for pair in _pairs(mine) if pair[0].changed or pair[1].changed]
        covered = {id(c) for c in defaults} | {id(c) for pair in drawn for c in pair}
        drawn += [[c] for c in mine if id(c) not in covered]
        groups[task] = ([defaults] if defaults else []) + drawn
    return groups


def write_figures(conditions: Sequence[ConditionResults], out: Path) -> dict[str, list[Path]]:
    """The fitness figures of each task: ``fitness_<task>.png`` (the defaults), then one per other reading."""
    figures: dict[str, list[Path]] = {}
    for task, groups in figure_groups(conditions).items():
        readings = [g for g in groups if any(c.changed for c in g)]
        names = {id(g): f'fitness_{task}_{n}.png' for n, g in enumerate(readings, 1)}
        figures[task] = [plot_condition_curves(task, g, out / names.get(id(g), f'fitness_{task}.png')) for g in groups]
    return figures
