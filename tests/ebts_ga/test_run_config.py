"""One resolve step for a run's settings: the coordinator, evolve and resume share it."""

import json

import pytest
import yaml

from ebts_ga.recording.bag_writer import QosInfo
from ebts_ga.ros import interfaces as ifc
from ebts_ga.ros.recorded_qos import profile_of, recorded_qos
from ebts_ga.run.config import RunConfig, SettingsError, resolve_run_config


@pytest.mark.parametrize('task,generations,rate,k2', [('collective', 2000, 0.01, 2000.0), ('hand', 1000, 0.1, 1600.0)])
def test_the_task_fills_in_its_paper_defaults(task, generations, rate, k2):
    config = resolve_run_config(task=task, agents=2, seed=3)
    assert config.generations == generations and config.ga.mutation_rate == rate
    assert config.task_params['scoring']['k2'] == k2
    assert config.ga.genome_length == config.spec.genome_length
    assert config.run_id.startswith(f'{task}-2a-s3-')
    explicit = resolve_run_config(task=task, generations=7, mutation_rate=0.5, run_id='x')
    assert (explicit.generations, explicit.ga.mutation_rate, explicit.run_id) == (7, 0.5, 'x')


def test_run_json_round_trips_and_a_damaged_one_is_refused():
    config = resolve_run_config(task='hand', agents=4, seed=1, task_params='{"goal_radius": 30}', run_id='r1')
    doc = json.loads(json.dumps(config.to_dict()))
    assert RunConfig.from_dict(doc) == config
    assert config.params().goal_radius == 30.0
    for key, value, message in [
        ('agents', 7, 'agents must be 1..4'),
        ('task', 'x', 'task must be one of'),
        ('run_id', '../up', 'run_id may hold'),
        ('ga', {'population': 1}, 'GA settings'),
    ]:
        with pytest.raises(SettingsError, match=message):
            RunConfig.from_dict({**doc, key: value})


@pytest.mark.parametrize(
    'settings,message',
    [
        ({'agents': 9}, 'agents must be 1..8, got 9'),
        ({'task_params': '{"warp": 1}'}, 'task_params: unknown CollectiveParams parameters: warp'),
        ({'task_params': 'not json'}, 'task_params is not JSON'),
        ({'task_params': '[1]'}, 'task_params must be a JSON object'),
        ({'generations': -1}, 'generations must be >= 0'),
        ({'seed': -2}, 'seed must be >= 0'),
        ({'crossover': 'sexual'}, 'crossover must be one of'),
        ({'population': 1}, 'population must be >= 2'),
        ({'run_id': 'a/b'}, 'run_id may hold'),
    ],
)
def test_bad_settings_are_one_line(settings, message):
    with pytest.raises(SettingsError, match=message) as caught:
        resolve_run_config(**settings)
    assert '\n' not in str(caught.value)


def test_recorded_qos_is_derived_from_the_topic_registry_and_plays_back_the_same():
    assert recorded_qos(ifc.BEST_TABLE.qos) == QosInfo(depth=20, reliability='reliable', durability='transient_local')
    assert recorded_qos(ifc.INDIVIDUALS.qos) == QosInfo(depth=200, reliability='reliable', durability='volatile')
    for profile in (ifc.LATCHED, ifc.JOBS, ifc.STATUS, ifc.SENSORS, ifc.SENSOR_DATA, ifc.COMMANDS):
        recorded = recorded_qos(profile)
        again = profile_of(QosInfo.from_channel(yaml.safe_dump([recorded.as_metadata()])))
        assert (again.depth, again.reliability, again.durability, again.history) == (
            profile.depth,
            profile.reliability,
            profile.durability,
            profile.history,
        )
