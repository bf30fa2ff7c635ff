"""Settings are checked before anything starts, and a coordinator-only host needs no simulator."""

from __future__ import annotations

import os
import subprocess

import pytest

from support.errors import one_error_line
from support.runs import history, reference_history, ros_args, run_budget, start_worker, wait_done


def without_ebts_sim(env: dict[str, str]) -> dict[str, str]:
    """The environment of a host where the ebts_sim package is not installed."""
    out = dict(env)
    for var in ('AMENT_PREFIX_PATH', 'PYTHONPATH', 'CMAKE_PREFIX_PATH', 'COLCON_PREFIX_PATH'):
        if var in out:
            out[var] = os.pathsep.join(p for p in out[var].split(os.pathsep) if '/ebts_sim' not in p)
    return out


def coordinator(env: dict[str, str], *params: str, timeout: float = 60) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        ['ros2', 'run', 'ebts_ga', 'coordinator', '--ros-args', *params],
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def test_the_simulator_package_is_really_gone(ros_env):
    env = without_ebts_sim(ros_env)
    assert subprocess.run(['python', '-c', 'import ebts_sim'], env=env, capture_output=True).returncode != 0
    missing = subprocess.run(['ros2', 'run', 'ebts_sim', 'worker', '--help'], env=env, capture_output=True, text=True)
    assert missing.returncode == 1 and "Package 'ebts_sim' not found" in missing.stderr


@pytest.mark.parametrize('workers', ['-1', '2'])
def test_local_workers_without_ebts_sim_fail_with_one_line_and_write_nothing(ros_env, tmp_path, workers):
    runs = tmp_path / 'runs'
    result = coordinator(
        without_ebts_sim(ros_env),
        '-p',
        f'workers:={workers}',
        '-p',
        f'output_dir:={runs}',
        '-p',
        'run_id:=nosim',
        '-p',
        'progress:=false',
    )
    assert result.returncode == 2
    assert "'ebts_sim'" in one_error_line('coordinator', result)
    assert not runs.exists()  # no run directory: nothing was started or written


@pytest.mark.reference(2, 4)
def test_a_coordinator_only_host_runs_with_workers_elsewhere(procs, ros_env, tmp_path):
    start_worker(procs, 'remote')  # the worker's host has ebts_sim; the coordinator's has not
    proc = procs.start(
        [
            'ros2',
            'run',
            'ebts_ga',
            'coordinator',
            *ros_args(
                {
                    'workers': 0,
                    'generations': 4,
                    'seed': 2,
                    'output_dir': tmp_path,
                    'run_id': 'nosim',
                    'progress': False,
                    'heartbeat_timeout': 1.5,
                }
            ),
        ],
        'coordinator',
        env=without_ebts_sim(ros_env),
    )
    wait_done(procs, proc, timeout=run_budget(4))
    assert history(tmp_path / 'nosim') == reference_history(2, 4)


@pytest.mark.parametrize(
    'params,message',
    [
        (['-p', 'agents:=9'], 'agents must be 1..8, got 9'),
        (['-p', 'agents:=0'], 'agents must be 1..8, got 0'),
        (['-p', 'task:=hand', '-p', 'agents:=5'], 'agents must be 1..4'),
        (['-p', 'task_params:=\'{"warp_drive": 1}\''], 'unknown CollectiveParams parameters: warp_drive'),
        (['-p', 'task_params:=\'{"robot_radius": "big"}\''], 'robot_radius must be a number'),
        (['-p', 'task_params:=\'{"scoring": {"k2": [1]}}\''], 'scoring.k2 must be a number'),
        (['-p', 'task_params:=\'{"goal_count": 2.5}\''], 'goal_count must be an integer'),
        (['-p', 'task_params:=\'{"wheel_speeds": [0, 1, "x", 3]}\''], 'wheel_speeds[2] must be a number'),
        (['-p', 'task:=hand', '-p', 'task_params:=\'{"link_lengths": [10.0, 10.0]}\''], 'out of reach'),
        (['-p', 'verify_fraction:=1.5'], 'verify_fraction must be in [0, 1], got 1.5'),
        (['-p', 'auth_key_file:=/nonexistent/run.key'], 'cannot read key file /nonexistent/run.key'),
    ],
)
def test_bad_task_settings_stop_the_coordinator_before_any_worker(ros_env, tmp_path, params, message):
    # default workers (-1): a run that got as far as its workers would have made its directory first
    runs = tmp_path / 'runs'
    result = coordinator(ros_env, '-p', f'output_dir:={runs}', '-p', 'progress:=false', *params)
    assert result.returncode == 2
    assert message in one_error_line('coordinator', result)
    assert not runs.exists()


@pytest.mark.parametrize(
    'args,message',
    [
        (['--agents', '9'], 'agents must be 1..8, got 9'),
        (['--task', 'hand', '--agents', '5'], 'agents must be 1..4'),
        (['--task-params', '{"warp_drive": 1}'], 'unknown CollectiveParams parameters: warp_drive'),
        (['--task-params', '{"goal_radius": "wide"}'], 'goal_radius must be a number'),
        (['--task-params', '[1, 2]'], 'task_params must be a JSON object'),
    ],
)
def test_bad_task_settings_stop_evolve_before_any_world(tmp_path, args, message):
    out = tmp_path / 'out'
    result = subprocess.run(
        ['ros2', 'run', 'ebts_sim', 'evolve', '--generations', '2', '--output-dir', str(out), *args],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert result.returncode == 2
    assert message in one_error_line('evolve', result)
    assert not out.exists()
