"""A campaign's plan without processes: conditions, seeds, variants, the order of runs, campaign.json."""

from __future__ import annotations

import json

import pytest

from ebts_ga.campaign.plan import Campaign, CampaignError, CampaignSpec, plan_from_arguments, read_plan


def plan(**changes):
    args = {
        'conditions': ['collective:2', 'hand:4@wide'],
        'seeds': '1-2,5',
        'generations': 3,
        'sets': ['population=12'],
        'variants': ['wide={"start_ring_radius": 90}'],
    }
    args.update(changes)
    return plan_from_arguments(args['conditions'], args['seeds'], args['generations'], args['sets'], args['variants'])


def test_runs_go_seed_by_seed_and_each_gets_the_shared_parameters_and_its_variant():
    spec = plan(variants=['wide={"robot_radius": 25}'], conditions=['collective:2', 'collective:4@wide'])
    names = [r.name for r in spec.runs()]
    assert names == [
        'collective-2a-s1', 'collective-4a-wide-s1', 'collective-2a-s2', 'collective-4a-wide-s2',
        'collective-2a-s5', 'collective-4a-wide-s5',
    ]  # fmt: skip
    plain, wide = spec.conditions
    assert spec.task_params(plain) == {} and spec.task_params(wide) == {'robot_radius': 25}
    parameters = spec.runs()[1].coordinator_parameters(spec)
    assert parameters['population'] == '12' and parameters['seed'] == '1' and parameters['agents'] == '4'


@pytest.mark.parametrize(
    ('changes', 'says'),
    [
        ({'conditions': []}, 'at least one condition'),
        ({'conditions': ['collective:2', 'collective:2']}, 'given twice'),
        ({'conditions': ['juggling:2']}, "condition 'juggling:2'"),
        ({'conditions': ['collective:two']}, 'is not task:agents'),
        ({'seeds': '5-1'}, 'is not a seed or a range'),
        ({'seeds': '-3'}, 'is not a seed or a range'),
        ({'generations': -1}, 'generations must be >= 0'),
        ({'sets': ['seed=3']}, 'set by the campaign itself'),
        ({'sets': ['population']}, 'is not key=value'),
        ({'variants': ['unused={}'], 'conditions': ['collective:2']}, "variant 'unused' is defined but no condition"),
        ({'variants': ['wide=[1]']}, 'variant wide must be a JSON object'),
        ({'variants': []}, "variant 'wide' is not defined"),
    ],
)
def test_a_plan_that_cannot_run_is_refused_with_its_reason(changes, says):
    with pytest.raises(CampaignError, match=says):
        plan(**changes)


def test_the_plan_is_kept_and_a_continue_takes_it_or_refuses_another(tmp_path):
    spec = plan(variants=['wide={"robot_radius": 25}'], conditions=['collective:2', 'collective:4@wide'])
    directory = tmp_path / 'campaign'
    Campaign.open(directory, spec)
    assert read_plan(directory) == spec
    assert CampaignSpec.from_dict(json.loads((directory / 'campaign.json').read_text())) == spec
    assert Campaign.open(directory, None).spec == spec  # continued: the kept plan
    assert Campaign.open(directory, spec).spec == spec  # the same plan again is a continue too
    with pytest.raises(CampaignError, match='a campaign of another plan'):
        Campaign.open(
            directory,
            plan(seeds='1', variants=['wide={"robot_radius": 25}'], conditions=['collective:2', 'collective:4@wide']),
        )
    assert read_plan(tmp_path / 'nowhere') is None
    with pytest.raises(CampaignError, match='is not a campaign'):
        Campaign.open(tmp_path / 'nowhere', None)
    (directory / 'campaign.json').write_text('{"campaign_version": ')
    with pytest.raises(CampaignError, match='is damaged'):
        read_plan(directory)
    busy = tmp_path / 'busy'
    busy.mkdir()
    (busy / 'something').write_text('x')
    with pytest.raises(CampaignError, match='exists and is not empty'):
        Campaign.open(busy, spec)
