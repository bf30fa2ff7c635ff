"""Coordinator and worker parameters: --params-file, -p, and clear errors for bad values."""

from __future__ import annotations

import json
import subprocess

import pytest

from support.runs import history, reference_history, run_budget, wait_done


@pytest.mark.reference(4, 6)
def test_params_file_configures_a_run(procs, tmp_path):
    params = tmp_path / 'run.yaml'
    params.write_text(f"""ebts_coordinator:
  ros__parameters:
    generations: 3
    seed: 4
    workers: 1
    crossover_rate: 1          # an integer where a float is declared: accepted
    run_id: from-file
    output_dir: {tmp_path}
    progress: false
    task_params: '{{"goal_radius": 40.0}}'
""")
    coordinator = procs.start(
        ['ros2', 'run', 'ebts_ga', 'coordinator', '--ros-args', '--params-file', str(params)], 'coordinator'
    )
    wait_done(procs, coordinator, timeout=run_budget(3))
    run_dir = tmp_path / 'from-file'
    assert history(run_dir) == reference_history(4, 6)[:3]
    config = json.loads((run_dir / 'run.json').read_text())
    assert config['generations'] == 3 and config['ga']['crossover_rate'] == 1.0
    assert config['task_params']['goal_radius'] == 40.0 and config['task_params']['goal_count'] == 8


@pytest.mark.parametrize(
    'args,message',
    [
        (['-p', 'agents:=two'], 'parameter agents must be an integer'),
        (['-p', 'task:=juggling'], "task must be one of"),
        (['-p', 'run_id:=../elsewhere'], 'run_id may hold'),
        (['-p', 'crossover:=sexual'], 'crossover must be one of'),
        (['-p', 'mutation_rate:=1.5'], 'mutation_rate must be in [0, 1]'),
        (['-p', 'resume:=/nonexistent/run'], 'is not a run directory'),
        (['-p', 'task_params:=not json'], 'task_params is not JSON'),
        (['-p', 'task_params.warp:=1'], 'unknown CollectiveParams parameters: warp'),
        (['-p', 'generation:=5'], "unknown parameter 'generation' (did you mean 'generations'?)"),
    ],
)
def test_bad_coordinator_parameters_give_one_clear_line(ros_env, tmp_path, args, message):
    result = subprocess.run(
        [
            'ros2',
            'run',
            'ebts_ga',
            'coordinator',
            '--ros-args',
            '-p',
            f'output_dir:={tmp_path}',
            '-p',
            'workers:=0',
            *args,
        ],
        env=ros_env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert result.returncode == 2
    assert 'Traceback' not in result.stderr
    errors = [line for line in result.stderr.splitlines() if line.startswith('coordinator: error:')]
    assert len(errors) == 1 and message in errors[0], result.stderr


def test_task_parameters_can_be_set_one_by_one_on_the_command_line_as_typed_in_bash(ros_env, tmp_path):
    # what bash passes for: -p task_params.goal_radius:=40.0 -p task_params.start_spots:=[1,4]
    #                       -p "task_params:='{\"ir_range\": 80}'"
    result = subprocess.run(
        ['ros2', 'run', 'ebts_ga', 'coordinator', '--ros-args', '-p', f'output_dir:={tmp_path}', '-p', 'workers:=0']
        + ['-p', 'worker_wait:=0.2', '-p', 'run_id:=dotted', '-p', 'task_params.goal_radius:=40.0']
        + ['-p', 'task_params.start_spots:=[1,4]', '-p', "task_params:='{\"ir_range\": 80}'"],
        env=ros_env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert result.returncode == 3, result.stderr  # no worker came: the run was made, then given up
    task_params = json.loads((tmp_path / 'dotted' / 'run.json').read_text())['task_params']
    assert (task_params['goal_radius'], task_params['start_spots'], task_params['ir_range']) == (40.0, [1, 4], 80)


def test_bad_worker_parameter_gives_one_clear_line(ros_env):
    result = subprocess.run(
        ['ros2', 'run', 'ebts_sim', 'worker', '--ros-args', '-p', 'heartbeat_period:=fast'],
        env=ros_env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert result.returncode == 2 and 'Traceback' not in result.stderr
    assert 'worker: error: parameter heartbeat_period must be a number' in result.stderr
