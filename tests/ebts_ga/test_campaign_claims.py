"""The paper's claims with a verdict each, decided from a campaign's results by the rules in campaign/claims.py."""

from __future__ import annotations

import itertools

import pytest

from ebts_ga.campaign.claims import paper_claims, rank_test
from ebts_ga.campaign.report import claims
from ebts_ga.campaign.results import EpisodeOutcome, RunResults, group_by_condition


def run(task: str, agents: int, seed: int, curve, episodes=(), **params) -> RunResults:
    return RunResults(
        name=f'{task}-{agents}a-s{seed}',
        task=task,
        agents=agents,
        seed=seed,
        planned_generations=len(curve),
        best_curve=tuple(float(x) for x in curve),
        evaluations=10 * len(curve),
        simulations=10,
        log2_search_space=128.0 if task == 'collective' else 256.0,
        elapsed_s=1.0,
        best_generation=len(curve) - 1,
        best_index=0,
        best_fitness=float(curve[-1]),
        best_episodes=tuple(episodes),
        task_params=params,
    )


def rising(end: float, generations: int, late: float = 0.0) -> list[float]:
    """A best curve that reaches ``end`` at once after generation 0, but the share ``late`` of the last quarter."""
    last_quarter = generations - 1 - generations // 4  # where claims.late_share starts counting
    return [0.0] + [end * (1 - late)] * last_quarter + [end] * (generations - 1 - last_quarter)


def episodes(delivered: int, behaviour: dict[str, int] | None = None) -> list[EpisodeOutcome]:
    return [EpisodeOutcome(e, 100.0, 50.0, e < delivered, e < delivered, behaviour) for e in range(8)]


def verdicts(results) -> dict[str, str]:
    return {c.paper: c.verdict for c in paper_claims(results)}


def brute_force_p(first, second) -> tuple[float, float]:
    """U of ``first`` and the two-sided p of the exact test, from every split of the pooled values."""

    def u(x, y):
        return sum((a > b) + 0.5 * (a == b) for a in x for b in y)

    pooled = [*first, *second]
    splits = []
    for chosen in itertools.combinations(range(len(pooled)), len(first)):
        rest = [pooled[i] for i in range(len(pooled)) if i not in chosen]
        splits.append(u([pooled[i] for i in chosen], rest))
    observed = u(first, second)
    tail = min(sum(s <= observed for s in splits), sum(s >= observed for s in splits)) / len(splits)
    return observed, min(1.0, 2 * tail)


@pytest.mark.parametrize(
    'first,second',
    [
        ([199.6, 199.6, 175.8, 175.8, 199.6], [308.9, 276.3, 276.4, 276.2, 308.9]),  # ties, as the hand's are
        ([1, 2, 2, 3, 5, 5], [2, 3, 3, 4, 6]),
        ([150.2, 466.0, 80.0], [607.0, 300.0, 90.0, 95.0]),
    ],
)
def test_the_rank_test_is_exact_over_every_split_of_the_seeds_ties_included(first, second):
    test = rank_test(first, second)
    assert (test.u, test.p) == pytest.approx(brute_force_p(first, second), rel=1e-12)
    assert test.sizes == (len(first), len(second))


def test_two_agents_beat_four_only_when_higher_and_significant():
    two = [run('collective', 2, s, rising(300 + s, 40)) for s in range(1, 6)]
    four = [run('collective', 4, s, rising(200 + s, 40)) for s in range(1, 6)]
    claim = next(c for c in paper_claims(group_by_condition(two + four)) if 'larger than that of 4' in c.paper)
    assert claim.verdict == 'matches'
    assert 'exact two-sided p = 0.0079' in claim.measured  # 5 against 5, fully separated: 2 / C(10, 5)
    inverted = [run('collective', 4, s, rising(400 + s, 40)) for s in range(1, 6)]
    assert verdicts(group_by_condition(two + inverted))[
        'collective: the fitness of 2 agents is larger than that of 4'
    ] == ('differs')
    few = group_by_condition(two[:2] + four[:2])  # higher, but 2 seeds each cannot reach p < 0.05
    assert verdicts(few)['collective: the fitness of 2 agents is larger than that of 4'] == 'differs'


def test_the_decrease_is_about_the_papers_within_half_of_it():
    two = [run('hand', 2, 1, rising(100, 40))]
    for four_final, verdict in ((70.0, 'matches'), (90.0, 'differs'), (55.0, 'matches'), (50.0, 'differs')):
        claim = next(
            c
            for c in paper_claims(group_by_condition([*two, run('hand', 4, 1, rising(four_final, 40))]))
            if 'decreased fraction' in c.paper
        )
        assert claim.verdict == verdict, (four_final, claim)


def test_saturation_is_judged_against_what_the_paper_says_of_each_condition():
    still = rising(500, 1000, late=0.2)  # a fifth of the rise in the last quarter: not saturated
    flat = rising(500, 1000, late=0.01)
    results = group_by_condition([run('hand', 2, 1, still), run('hand', 4, 1, flat)])
    found = verdicts(results)
    assert found['hand, 1 hand (2 fingertips): fitness does not become saturated at 1,000 generations'] == 'matches'
    assert found['hand, 2 hands (4 fingertips): fitness almost becomes saturated at 1,000 generations'] == 'matches'
    swapped = verdicts(group_by_condition([run('hand', 2, 1, flat), run('hand', 4, 1, still)]))
    assert swapped['hand, 1 hand (2 fingertips): fitness does not become saturated at 1,000 generations'] == 'differs'
    assert swapped['hand, 2 hands (4 fingertips): fitness almost becomes saturated at 1,000 generations'] == 'differs'
    short = verdicts(group_by_condition([run('hand', 4, 1, rising(500, 100, late=0.01))]))  # not run that far
    assert short['hand, 2 hands (4 fingertips): fitness almost becomes saturated at 1,000 generations'] == (
        'not measured'
    )
    assert short['hand, 2 hands (4 fingertips): fitness "around 56[0]" at 1,000 generations'] == 'not measured'


def test_over_250_completes_the_task_only_if_every_run_above_it_delivers_everywhere():
    # inside the goal but off its centre: E1 = K1 / d < 100; the episode outside the goal does not count
    inside = [EpisodeOutcome(0, 25.0, 10.0, True, True), EpisodeOutcome(1, 100.0, 12.5, True, True)]
    outside = [EpisodeOutcome(2, 90.0, 0.0, False, False)]
    results = group_by_condition(
        [run('collective', 4, 1, [0, 100], inside), run('collective', 4, 2, [0, 300], outside)]
    )
    (claim,) = [c for c in paper_claims(results) if 'over 25[0]' in c.paper and 'per episode' not in c.paper]
    assert claim.verdict == 'differs'  # seed 2 ends above 250 and delivers nowhere
    assert '1 of 2 seeds end above 250; of those, 0 deliver in all 8 episodes (deliveries by seed: 2, 0)' in (
        claim.measured
    )
    assert 'scores E1 + E2 35.0 to 112.5' in claim.measured
    everywhere = [run('collective', 2, 1, [0, 300], episodes(8)), run('collective', 2, 2, [0, 200], episodes(3))]
    assert (
        verdicts(group_by_condition(everywhere))[
            'collective, 2 robots: "a fitness value over 25[0] is high enough to complete this task"'
        ]
        == 'matches'
    )
    below = verdicts(group_by_condition([run('collective', 2, 1, [0, 220], episodes(8))]))
    assert below['collective, 2 robots: "a fitness value over 25[0] is high enough to complete this task"'] == (
        'not measured'
    )
    per_episode = (
        'collective, 2 robots: "a fitness value over 25[0] is high enough to complete this task", '
        'read as 25 per episode (200 over the 8)'
    )
    assert below[per_episode] == 'matches'  # 220 is over 200, and it delivers everywhere


def test_behaviour_claims_come_from_the_counts_and_are_not_measured_without_them():
    counts = {'robot_contact_frames': 0, 'obstruction_frames': 3, 'grasp_frames': 5}
    none = {'robot_contact_frames': 0, 'obstruction_frames': 0, 'grasp_frames': 0}
    obstruct = 'collective, 4 robots: "the agents sometimes obstruct each other"'
    grasp = 'hand, 2 hands (4 fingertips): "the multi-fingered hands grasped the object and transferred it to the goal"'
    found = verdicts(
        group_by_condition(
            [
                run('collective', 4, 1, [0, 1], episodes(2, counts)),
                run('collective', 4, 2, [0, 1], episodes(2, counts)),
                run('collective', 4, 3, [0, 1], episodes(2, none)),
                run('hand', 4, 1, [0, 1], episodes(5, counts)),
            ]
        )
    )
    assert found[obstruct] == 'matches'  # 2 of 3 seeds
    assert found[grasp] == 'matches'
    assert found['"the collective robots could convey the object to the goal through cooperative work"'] == (
        'not measured'
    )
    unrecorded = verdicts(group_by_condition([run('collective', 4, 1, [0, 1], episodes(2)), run('hand', 4, 1, [0, 1])]))
    assert unrecorded[obstruct] == 'not measured' and unrecorded[grasp] == 'not measured'
    ungrasped = verdicts(group_by_condition([run('hand', 4, 1, [0, 1], episodes(5, none))]))
    assert ungrasped[grasp] == 'differs'


def test_the_initial_position_claim_needs_every_start_delivered_in_most_seeds():
    claim = 'hand, 2 hands (4 fingertips): "this task does not depend on the initial position of the object"'
    most = [run('hand', 4, s, [0, 1], episodes(8)) for s in (1, 2)] + [run('hand', 4, 3, [0, 1], episodes(7))]
    assert verdicts(group_by_condition(most))[claim] == 'matches'  # the last start: 2 of 3 seeds
    some = [run('hand', 4, 1, [0, 1], episodes(8)), run('hand', 4, 2, [0, 1], episodes(6))]
    assert verdicts(group_by_condition(some))[claim] == 'differs'  # the last two starts: 1 of 2 seeds


def test_the_section_lists_every_claim_with_its_verdict_and_counts_them():
    results = group_by_condition([run('collective', 2, 1, rising(300, 2000)), run('hand', 4, 1, rising(560, 1000))])
    lines = claims(results)
    rows = [line for line in lines if line.startswith('| ') and not line.startswith('| the paper')]
    assert len(rows) == len(paper_claims(results))
    assert '| collective: 20,000 simulation trials, against a search space of 2^128 | 20,000 trials per run' in (
        '\n'.join(rows)
    )
    assert rows[-1].endswith('| matches |')  # hand: 10,000 trials against 2^256
    found = verdicts(results)
    assert found['hand, 2 hands (4 fingertips): fitness "around 56[0]" at 1,000 generations'] == 'matches'
    counted = {v: list(found.values()).count(v) for v in ('matches', 'differs', 'not measured')}
    assert f'{counted["matches"]} matches, {counted["differs"]} differs, {counted["not measured"]} not measured' in (
        '\n'.join(lines)
    )
