"""The paper's claims, each with what a campaign measured and a verdict: matches, differs or not measured.

Each claim is the paper's sentence (its lost 0 digits read as docs/design.md,
section 2, reads them) and a rule that decides it from the runs. The rules
come from the paper's words, not from any outcome (none is tuned to a
result); where the words are vague ("almost saturated", "sometimes", "about
10 %") the rule says the threshold it uses:

* a curve **slows** when more than a quarter of its rise (the mean over
  seeds of the best fitness, generation 0 to the last) comes in the first
  quarter of the generations;
* a curve is **saturated** when less than ``SATURATED_SHARE`` (5 %) of its
  rise comes in the last quarter;
* **2 agents beat 4** when the mean final best of 2 is higher and an exact
  two-sided Mann-Whitney U test over the seeds (every split of the pooled
  finals, so ties are handled exactly; scipy) gives p < ``SIGNIFICANCE``;
* **about x %** is met within half of x either side;
* **over 25[0]** is read two ways, each its own row: 250 for the fitness
  (a sum over the 8 episodes), or 25 per episode (200 for the sum);
* **around 560** is met within ``AROUND`` (10 %);
* **sometimes** and **grasped and transferred**: in more than half of the
  seeds' best tables (or of their delivered episodes).

A claim whose measure the runs cannot give (no such condition, episode
records without behaviour counts) is "not measured", and says what is missing.
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Sequence
from dataclasses import dataclass

from .results import ConditionResults, decrease_percent, early_share

MATCHES, DIFFERS, NOT_MEASURED = 'matches', 'differs', 'not measured'
# The paper's figures (docs/design.md, section 2: its text lost every 0 digit; these are our readings).
PAPER_DECREASE = {'collective': 10.0, 'hand': 30.0}  # % lower with 4 agents than with 2
PAPER_TRIALS = {'collective': (20_000, 128), 'hand': (10_000, 256)}  # trials, log2 of the search space
COLLECTIVE_ENOUGH = 250.0  # "over 25[0]" completes the task: the fitness, a sum over the episodes
COLLECTIVE_ENOUGH_PER_EPISODE = 25.0  # the other reading of the scale: "over 25" as a mean per episode
EPISODES = 8
TWO_HANDS_AT_1000 = 560.0  # "around 56[0]"
# Where the paper's words are vague: the thresholds of the rules above.
SATURATED_SHARE = 0.05
SIGNIFICANCE = 0.05
AROUND = 0.10
# What the paper says of each condition's curve at its last generation: saturated or not.
PAPER_SATURATED = {('collective', 2): False, ('collective', 4): False, ('hand', 2): False, ('hand', 4): True}


@dataclass(frozen=True)
class Claim:
    """One of the paper's claims, what the runs measured for it, and the verdict."""

    paper: str
    measured: str
    verdict: str


@dataclass(frozen=True)
class RankTest:
    """An exact two-sided Mann-Whitney U test of two conditions' final best fitness over their seeds."""

    u: float  # U of the first sample
    p: float
    sizes: tuple[int, int]

    def text(self) -> str:
        """How a report states it."""
        p = 'no test with one seed' if math.isnan(self.p) else f'exact two-sided p = {self.p:.4f}'
        return f'Mann-Whitney U = {self.u:g} (n = {self.sizes[0]}, {self.sizes[1]}), {p}'


def rank_test(first: Sequence[float], second: Sequence[float]) -> RankTest:
    """The exact Mann-Whitney U test of ``first`` against ``second`` (all splits of the pooled values: ties exact).

    With fewer than two values on a side there is no test: p is NaN.
    """
    sizes = (len(first), len(second))
    if min(sizes) < 2:  # no test: p is NaN
        return RankTest(sum((a > b) + 0.5 * (a == b) for a in first for b in second), math.nan, sizes)
    from scipy.stats import PermutationMethod, mannwhitneyu  # a second to import: only reports pay it

    result = mannwhitneyu(first, second, alternative='two-sided', method=PermutationMethod(n_resamples=math.inf))
    return RankTest(float(result.statistic), float(result.pvalue), sizes)


def late_share(condition: ConditionResults) -> float:
    """Share of the mean curve's rise (generation 0 to the end) that comes in the last quarter of the generations."""
    mean, _, _ = condition.curve_band()
    rise = mean[-1] - mean[0]
    if rise <= 0 or len(mean) < 4:
        return math.nan
    return (mean[-1] - mean[_last_quarter(len(mean))]) / rise


def fmt(x: float, digits: int = 1) -> str:
    """A report's number: thousands separated, ``digits`` decimals, 'n/a' when not finite."""
    return 'n/a' if not math.isfinite(x) else f'{x:,.{digits}f}'


def _last_quarter(length: int) -> int:
    """The generation a curve of ``length`` generations starts its last quarter from."""
    return length - 1 - length // 4


def _seeds_still_rising(condition: ConditionResults) -> int:
    """Seeds whose best fitness rose in the last quarter of their generations."""
    return sum(r.best_curve[-1] > r.best_curve[_last_quarter(len(r.best_curve))] for r in condition.runs)


def _rise(c: ConditionResults) -> Claim:
    mean = c.curve_band()[0]
    share = early_share(c)
    slows = mean[-1] > mean[0] and math.isfinite(share) and share > 0.25
    return Claim(
        f'{c.base_label}: "fitness increases with increase of generation, and the rate of fitness increase decreases"',
        f'mean best {fmt(mean[0])} at generation 0, {fmt(mean[-1])} at {len(mean) - 1}; '
        f'{fmt(100 * share, 0)} % of the rise in the first quarter of the generations',
        MATCHES if slows else DIFFERS,
    )


def _saturation(c: ConditionResults, generations: int) -> Claim:
    saturated = PAPER_SATURATED[c.task, c.agents]
    words = 'almost becomes saturated' if saturated else 'does not become saturated'
    share = late_share(c)
    ours = math.isfinite(share) and share < SATURATED_SHARE
    return Claim(
        f'{c.base_label}: fitness {words} at {generations:,} generations',
        f'{fmt(100 * share)} % of the mean curve\'s rise in the last quarter (saturated: under '
        f'{100 * SATURATED_SHARE:.0f} %); {_seeds_still_rising(c)} of {len(c.runs)} seeds still rose there',
        NOT_MEASURED
        if not math.isfinite(share) or len(c.curve_band()[0]) < generations
        else (MATCHES if ours == saturated else DIFFERS),
    )


def _completes(c: ConditionResults, threshold: float, reading: str = '') -> Claim:
    """The claim that a fitness over 25[0] completes the task, read as ``threshold`` (``reading`` says how)."""
    above = [r for r in c.runs if r.final_best > threshold]
    complete = [r for r in above if r.deliveries == len(r.best_episodes)]
    inside = [e for r in c.runs for e in r.best_episodes if e.ends_inside]
    worth = (
        f'; an episode that ends inside the goal scores E1 + E2 {fmt(min(e.e1 + e.e2 for e in inside))} to '
        f'{fmt(max(e.e1 + e.e2 for e in inside))}'
        if inside
        else ''
    )
    return Claim(
        f'{c.base_label}: "a fitness value over 25[0] is high enough to complete this task"{reading}',
        f'{len(above)} of {len(c.runs)} seeds end above {threshold:.0f}; of those, {len(complete)} '
        f'deliver in all 8 episodes (deliveries by seed: {", ".join(str(r.deliveries) for r in c.runs)})' + worth,
        NOT_MEASURED if not above else (MATCHES if len(complete) == len(above) else DIFFERS),
    )


def _enough(c: ConditionResults) -> list[Claim]:
    mean = c.summary()['mean']
    per_episode = COLLECTIVE_ENOUGH_PER_EPISODE * EPISODES
    return [
        _completes(c, COLLECTIVE_ENOUGH),
        _completes(c, per_episode, f', read as 25 per episode ({per_episode:.0f} over the {EPISODES})'),
        Claim(
            f'{c.base_label}: "sufficient behavior performance at the 2,[000]th generation"',
            f'mean final best {fmt(mean)} (sufficient: over {COLLECTIVE_ENOUGH:.0f})',
            MATCHES if mean > COLLECTIVE_ENOUGH else DIFFERS,
        ),
    ]


def _fewer_beat_more(two: ConditionResults, four: ConditionResults) -> list[Claim]:
    test = rank_test(two.final(), four.final())
    means = two.summary()['mean'], four.summary()['mean']
    beat = means[0] > means[1] and test.p < SIGNIFICANCE
    change = -decrease_percent(two, four)
    paper = PAPER_DECREASE[two.task]
    return [
        Claim(
            f'{two.task}: the fitness of 2 agents is larger than that of 4',
            f'mean final best {fmt(means[0])} ({two.agents} agents) against {fmt(means[1])} ({four.agents}); '
            f'{test.text()}',
            NOT_MEASURED if math.isnan(test.p) else (MATCHES if beat else DIFFERS),
        ),
        Claim(
            f'{two.task}: "the decreased fraction of the largest fitness" with 4 agents is about {paper:.0f} %',
            f'{change:+,.1f} % (about: {-1.5 * paper:+.0f} % to {-0.5 * paper:+.0f} %)',
            MATCHES if -1.5 * paper <= change <= -0.5 * paper else DIFFERS,
        ),
    ]


def _counted(c: ConditionResults) -> bool:
    """Whether every best episode of every seed recorded its behaviour counts (there are some episodes)."""
    episodes = [e.behaviour for r in c.runs for e in r.best_episodes]
    return bool(episodes) and all(b is not None for b in episodes)


def _obstruction(four: ConditionResults) -> Claim:
    paper = 'collective, 4 robots: "the agents sometimes obstruct each other"'
    if not _counted(four):
        return Claim(paper, 'the episode records hold no behaviour counts', NOT_MEASURED)
    seeds = [sum(e.behaviour['obstruction_frames'] for e in r.best_episodes if e.behaviour) for r in four.runs]
    showing = sum(s > 0 for s in seeds)
    return Claim(
        paper,
        f'the best tables of {showing} of {len(seeds)} seeds are obstructed (robot-frames with another robot in '
        f'the way of a move: {fmt(statistics.fmean(seeds))} per seed over 8 episodes)',
        MATCHES if showing > len(seeds) / 2 else DIFFERS,
    )


def _grasp(c: ConditionResults) -> Claim:
    paper = f'{c.base_label}: "the multi-fingered hands grasped the object and transferred it to the goal"'
    if not _counted(c):
        return Claim(paper, 'the episode records hold no behaviour counts', NOT_MEASURED)
    delivered = [e for r in c.runs for e in r.best_episodes if e.ends_inside]
    grasped = [e for e in delivered if e.behaviour and e.behaviour['grasp_frames'] > 0]
    if not delivered:
        return Claim(paper, 'no best table brings the object into the goal', DIFFERS)
    return Claim(
        paper,
        f'{len(grasped)} of the {len(delivered)} delivered episodes of the best tables show a grasp (two fingertips '
        'on opposite sides of the object)',
        MATCHES if len(grasped) > len(delivered) / 2 else DIFFERS,
    )


def _initial_position(c: ConditionResults) -> Claim:
    per_episode = c.deliveries_per_episode()
    seeds = len(c.runs)
    return Claim(
        f'{c.base_label}: "this task does not depend on the initial position of the object"',
        f'the best tables deliver from each of the {len(per_episode)} starts in '
        f'{", ".join(f"{n}/{seeds}" for n in per_episode)} seeds (independent: every start in more than half)',
        MATCHES if min(per_episode, default=0) > seeds / 2 else DIFFERS,
    )


def _two_hands_value(four: ConditionResults) -> Claim:
    mean = four.curve_band()[0]
    last = min(999, len(mean) - 1)
    low, high = (1 - AROUND) * TWO_HANDS_AT_1000, (1 + AROUND) * TWO_HANDS_AT_1000
    return Claim(
        f'{four.base_label}: fitness "around 56[0]" at 1,000 generations',
        f'mean best {fmt(mean[last])} at generation {last} (around: {low:.0f} to {high:.0f})',
        NOT_MEASURED if last < 999 else (MATCHES if low <= mean[last] <= high else DIFFERS),
    )


def _trials(task: str, conditions: Sequence[ConditionResults]) -> Claim:
    trials, space = PAPER_TRIALS[task]
    runs = [r for c in conditions if c.task == task for r in c.runs]
    spent = sorted({r.evaluations for r in runs})
    ours = runs[0].log2_search_space
    fraction = math.log2(max(spent)) - ours
    return Claim(
        f'{task}: {trials:,} simulation trials, against a search space of 2^{space}',
        f'{", ".join(f"{t:,}" for t in spent)} trials per run against 2^{ours:.0f} tables: 2^{fraction:.1f} of the '
        'space',
        MATCHES if spent == [trials] and round(ours) == space else DIFFERS,
    )


def paper_claims(conditions: Sequence[ConditionResults]) -> list[Claim]:
    """Every claim of the paper's results and conclusion that the report checks, in the paper's order.

    The conditions that keep the task defaults stand for the paper's; a claim whose condition is missing
    is not measured.
    """
    from ..core import get_task

    by = {(c.task, c.agents): c for c in conditions if not c.changed}
    out: list[Claim] = []
    for key in (('collective', 2), ('collective', 4), ('hand', 2), ('hand', 4)):
        c = by.get(key)
        if c is None:
            continue
        out.append(_rise(c))
        out.append(_saturation(c, get_task(c.task).paper_generations))
        if c.task == 'collective':
            out += _enough(c)
    for task in ('collective', 'hand'):
        two, four = by.get((task, 2)), by.get((task, 4))
        if two is not None and four is not None:
            out += _fewer_beat_more(two, four)
    if ('collective', 4) in by:
        out.append(_obstruction(by['collective', 4]))
    if ('collective', 2) in by or ('collective', 4) in by:
        out.append(
            Claim(
                '"the collective robots could convey the object to the goal through cooperative work"',
                'the episode records count no frames in which two robots push the object together',
                NOT_MEASURED,
            )
        )
    for key in (('hand', 2), ('hand', 4)):
        if key in by:
            out.append(_grasp(by[key]))
    if ('hand', 4) in by:
        out.append(_initial_position(by['hand', 4]))
        out.append(_two_hands_value(by['hand', 4]))
    for task in PAPER_TRIALS:
        if any(c.task == task for c in conditions):
            out.append(_trials(task, conditions))
    return out
