"""The report's sensitivity section (which reading of a lost number gives the paper's claims) and its figures."""

from __future__ import annotations

from ebts_ga.campaign.report import figure_groups, run_readings, sensitivity
from ebts_ga.campaign.results import ConditionResults, RunResults, changed_params, group_by_condition


def run(agents: int, seed: int, curve: list[float], episodes=(), **params) -> RunResults:
    return RunResults(
        name=f'collective-{agents}a-s{seed}',
        task='collective',
        agents=agents,
        seed=seed,
        planned_generations=len(curve),
        best_curve=tuple(curve),
        evaluations=10,
        simulations=10,
        log2_search_space=128.0,
        elapsed_s=1.0,
        best_generation=len(curve) - 1,
        best_index=0,
        best_fitness=curve[-1],
        best_episodes=tuple(episodes),
        task_params=params,
    )


def conditions() -> list[ConditionResults]:
    # defaults: 4 robots far above 2 (inverted); slow wheels: 4 robots 12 % below 2; diagonal starts: 2 % below
    return group_by_condition(
        [
            run(2, 1, [0, 80, 90, 100]),
            run(4, 1, [0, 400, 450, 500]),
            run(2, 1, [0, 150, 190, 200], wheel_speeds=[0, 1, 2, 3]),
            run(2, 2, [0, 100, 150, 200], wheel_speeds=[0, 1, 2, 3]),
            run(4, 1, [0, 160, 170, 176], wheel_speeds=[0, 1, 2, 3]),
            run(2, 1, [0, 300, 500, 510], start_spots=[1, 4]),
        ]
    )


def test_each_reading_is_a_row_and_the_closest_to_the_paper_is_named():
    lines = sensitivity(conditions())
    text = '\n'.join(lines)
    assert '| the defaults | 1, 1 | 100.0 | 500.0 | +400.0 % | no | 80 %, 80 % |' in lines
    assert '| `wheel_speeds` [0, 1, 2, 3] | 2, 1 | 200.0 | 176.0 | -12.0 % | yes | 62 %, 91 % |' in lines
    assert '| `start_spots` [1, 4] (2 agents) | 1, 1 | 510.0 | 500.0 | -2.0 % | yes | 59 %, 80 % |' in lines
    assert (
        'Readings under which 2 agents beat 4, as in the paper: `start_spots` [1, 4] (2 agents); '
        '`wheel_speeds` [0, 1, 2, 3].'
    ) in lines
    assert "Closest to the paper's about -10.0 %: `wheel_speeds` [0, 1, 2, 3] (-12.0 %)." in lines
    assert text.count('### collective') == 1


def test_one_reading_per_task_makes_no_section():
    defaults_only = [c for c in conditions() if not c.changed]
    assert sensitivity(defaults_only) == []


def test_the_readings_listed_are_those_of_the_runs_that_keep_the_defaults():
    ours = [0.0, 2.0, 4.0, 6.0]
    assert changed_params('collective', {'wheel_speeds': ours}) == {}  # these are the defaults
    variant = run(2, 1, [0, 1, 2, 3], wheel_speeds=[0.0, 4.0, 8.0, 12.0], ir_range=60.0)
    default = run(4, 1, [0, 1, 2, 4], wheel_speeds=ours, ir_range=60.0)
    for order in ([variant, default], [default, variant]):
        assert run_readings(group_by_condition(order)) == {'collective': {'wheel_speeds': ours, 'ir_range': 60.0}}
    alone = run_readings(group_by_condition([variant]))  # no run keeps the defaults: the variant's values stand
    assert alone == {'collective': {'wheel_speeds': [0.0, 4.0, 8.0, 12.0], 'ir_range': 60.0}}


def test_every_condition_is_drawn_the_defaults_first_then_each_reading_against_its_partner():
    groups = figure_groups(conditions())['collective']
    drawn = [[(c.agents, c.changed) for c in group] for group in groups]
    assert drawn == [
        [(2, {}), (4, {})],
        [(2, {'start_spots': [1, 4]}), (4, {})],  # a 2-robot reading against the default 4 robots
        [(2, {'wheel_speeds': [0, 1, 2, 3]}), (4, {'wheel_speeds': [0, 1, 2, 3]})],
    ]
    lone = run(4, 1, [0, 1, 2, 3], ir_range=90.0)  # a reading with no 2-robot runs is drawn alone
    last = figure_groups([*conditions(), *group_by_condition([lone])])['collective'][-1]
    assert [(c.agents, c.changed) for c in last] == [(4, {'ir_range': 90.0})]
