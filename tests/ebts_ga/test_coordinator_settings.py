"""The coordinator's parameters resolved without ROS: a new run's config, a resume, the session's options."""

from __future__ import annotations

import os

import pytest

from ebts_ga.run.settings import PARAMETERS, resolve_coordinator_settings


def values(**changes):
    out = {name: default for name, (default, _) in PARAMETERS.items()}
    out.update(changes)
    return out


def test_defaults_give_the_papers_collective_run_and_one_local_worker_per_core():
    config, options = resolve_coordinator_settings(values(seed=7, run_id='r'))
    assert config is not None and (config.task, config.agents, config.generations) == ('collective', 2, 2000)
    assert config.ga.seed == 7 and config.run_id == 'r'
    assert options.local_workers == os.cpu_count() and options.min_workers == 1
    _, elsewhere = resolve_coordinator_settings(values(workers=0))
    assert elsewhere.local_workers == 0


def test_a_resume_takes_no_config_and_a_check_needs_two_workers(tmp_path):
    config, options = resolve_coordinator_settings(values(resume=str(tmp_path), verify_fraction=0.25, min_workers=1))
    assert config is None and options.resume == str(tmp_path)
    assert options.min_workers == 2 and options.verify_fraction == 0.25


def test_the_key_file_is_the_parameter_or_else_the_environments(tmp_path, monkeypatch):
    monkeypatch.setenv('EBTS_AUTH_KEY_FILE', str(tmp_path / 'env.key'))
    assert resolve_coordinator_settings(values())[1].auth_key_file == str(tmp_path / 'env.key')
    given = resolve_coordinator_settings(values(auth_key_file=str(tmp_path / 'given.key')))[1]
    assert given.auth_key_file == str(tmp_path / 'given.key')


@pytest.mark.parametrize(
    ('changes', 'says'),
    [
        ({'heartbeat_timeout': 0.0}, 'heartbeat_timeout must be > 0'),
        ({'worker_wait': -1.0}, 'worker_wait must be > 0'),
        ({'max_batch': 0}, 'max_batch must be >= 1'),
        ({'min_workers': 0}, 'min_workers must be >= 1'),
        ({'verify_fraction': 1.5}, r'verify_fraction must be in \[0, 1\]'),
        ({'workers': -2}, 'workers must be -1'),
        ({'task': 'juggling'}, 'task must be one of'),
        ({'task_params': '[1]'}, 'task_params must be a JSON object'),
        ({'task_params': '{"robot_radius": "big"}'}, 'robot_radius must be a number'),
    ],
)
def test_a_bad_value_is_one_error_that_says_why(changes, says):
    with pytest.raises(ValueError, match=says):  # SettingsError, or the task's own ValueError
        resolve_coordinator_settings(values(**changes))
