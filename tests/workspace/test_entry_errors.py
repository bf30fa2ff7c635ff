"""Every entry point answers bad input with one line and a non-zero status, never a traceback."""

from __future__ import annotations

import subprocess

import pytest


def one_line(result: subprocess.CompletedProcess[str], prog: str) -> str:
    assert 'Traceback' not in result.stderr, result.stderr
    errors = [line for line in result.stderr.splitlines() if line.startswith(f'{prog}: error:')]
    assert len(errors) == 1, result.stderr
    return errors[0]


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
    assert "Couldn't parse trailing -p flag" in one_line(result, executable)


def test_a_table_file_nested_too_deeply(tmp_path):
    deep = tmp_path / 'deep.json'
    deep.write_text('[' * 100_000 + ']' * 100_000)
    result = subprocess.run(
        ['ros2', 'run', 'ebts_ga', 'table', 'check', str(deep)], capture_output=True, text=True, timeout=60
    )
    assert result.returncode == 1 and 'nested too deeply' in one_line(result, 'table')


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
    assert result.returncode == 1 and '/proc/ebts-cannot-exist' in one_line(result, prog)
