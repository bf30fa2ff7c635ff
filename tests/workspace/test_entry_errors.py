"""Every entry point answers bad input with one line and a non-zero status, never a traceback."""

from __future__ import annotations

import subprocess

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
