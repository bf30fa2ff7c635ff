"""Every entry point answers bad input with one line and a non-zero status, never a traceback."""

from __future__ import annotations

import subprocess
import sys

import pytest

from support.errors import one_error_line


@pytest.mark.parametrize(
    'package,executable',
    [('ebts_ga', 'coordinator'), ('ebts_ga', 'agent'), ('ebts_sim', 'worker'), ('ebts_sim', 'world')],
)
def test_malformed_ros_arguments(ros_env, package, executable):
    result = subprocess.run(
        ['ros2', 'run', package, executable, '--ros-args', '-p'],
        env=ros_env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert result.returncode == 2
    assert "Couldn't parse trailing -p flag" in one_error_line(executable, result)


NODES = [
    ('ebts_ga', 'coordinator', 'generation', 'generations'),
    ('ebts_ga', 'agent', 'sensor_qoss', 'sensor_qos'),
    ('ebts_sim', 'worker', 'worker', 'worker_id'),
    ('ebts_sim', 'world', 'frame', 'frames'),
]


def run_node(ros_env, package, executable, *args, cwd=None):
    return subprocess.run(
        ['ros2', 'run', package, executable, *args], env=ros_env, capture_output=True, text=True, timeout=60, cwd=cwd
    )


@pytest.mark.parametrize('package,executable,typo,meant', NODES)
def test_a_mistyped_parameter_is_refused_with_the_name_it_resembles(
    ros_env, tmp_path, package, executable, typo, meant
):
    result = run_node(ros_env, package, executable, '--ros-args', '-p', f'{typo}:=5', cwd=tmp_path)
    assert result.returncode == 2, result.stderr
    line = one_error_line(executable, result)
    assert line == f"{executable}: error: unknown parameter '{typo}' (did you mean '{meant}'?)", line
    assert [p.name for p in tmp_path.iterdir() if p.name != 'ros_log'] == []  # no run directory (runs/)


@pytest.mark.parametrize('package,executable,typo,meant', NODES)
def test_a_params_file_may_share_a_wildcard_section_but_not_mistype_the_nodes_own(
    ros_env, tmp_path, package, executable, typo, meant
):
    node = {'coordinator': 'ebts_coordinator', 'agent': 'ebts_agent', 'worker': 'ebts_worker', 'world': 'ebts_world'}
    shared = tmp_path / 'shared.yaml'
    shared.write_text(f'/**:\n  ros__parameters:\n    {typo}: 5\n    someone_elses: 1\n')
    own = tmp_path / 'own.yaml'
    own.write_text(f'{node[executable]}:\n  ros__parameters:\n    {typo}: 5\n')
    refused = run_node(ros_env, package, executable, '--ros-args', '--params-file', str(own), '--help')
    assert refused.returncode == 0 and 'usage: ros2 run' in refused.stdout  # --help wins, before anything
    refused = run_node(ros_env, package, executable, '--ros-args', '--params-file', str(own), '-p', 'zz_bogus:=1')
    assert refused.returncode == 2
    assert f"unknown parameter '{typo}'" in one_error_line(executable, refused)
    # the shared section alone passes the check: the node then fails (or starts) for reasons of its own
    accepted = run_node(ros_env, package, executable, '--ros-args', '--params-file', str(shared), '-p', 'zz_bogus:=1')
    assert "unknown parameter 'zz_bogus'" in one_error_line(executable, accepted)


@pytest.mark.parametrize('package,executable', [(p, e) for p, e, _, _ in NODES])
def test_help_after_ros_args_shows_the_usage_and_an_unknown_ros_flag_gives_one_line(ros_env, package, executable):
    helped = run_node(ros_env, package, executable, '--ros-args', '--help')
    assert helped.returncode == 0 and helped.stdout.startswith(f'usage: ros2 run {package} {executable}')
    assert 'Traceback' not in helped.stderr
    unknown = run_node(ros_env, package, executable, '--ros-args', '--no-such-flag')
    assert unknown.returncode == 2
    assert '--no-such-flag' in one_error_line(executable, unknown)


def test_a_table_file_nested_too_deeply(tmp_path):
    deep = tmp_path / 'deep.json'
    deep.write_text('[' * 100_000 + ']' * 100_000)
    result = subprocess.run(
        ['ros2', 'run', 'ebts_ga', 'table', 'check', str(deep)], capture_output=True, text=True, timeout=60
    )
    assert result.returncode == 1 and 'nested too deeply' in one_error_line('table', result)


@pytest.mark.parametrize(
    'args,prog',
    [
        (['ebts_sim', 'render', '--task', 'collective', '--genome', '1' * 128], 'render'),
        (['ebts_sim', 'evolve', '--generations', '2'], 'evolve'),
    ],
)
def test_an_output_directory_that_cannot_be_made(args, prog):
    result = subprocess.run(
        ['ros2', 'run', *args, '--output-dir', '/proc/ebts-cannot-exist'], capture_output=True, text=True, timeout=120
    )
    assert result.returncode == 1 and '/proc/ebts-cannot-exist' in one_error_line(prog, result)


def test_no_output_carries_pybullets_banner(tmp_path):
    plain = subprocess.run([sys.executable, '-c', 'import pybullet'], capture_output=True, text=True, timeout=60)
    assert 'pybullet build time' in plain.stderr  # what pybullet prints when imported as it is
    result = subprocess.run(
        ['ros2', 'run', 'ebts_sim', 'evolve', '--generations', '1', '--population', '2', '--no-progress']
        + ['--output-dir', str(tmp_path / 'out')],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 0, result.stderr[-2000:]
    assert 'pybullet build time' not in result.stdout + result.stderr
    assert result.stdout.splitlines() == [str((tmp_path / 'out').resolve())]  # only what evolve itself says
