"""`ros2 run` finds every declared executable; the fallback answers as ros2run does."""

from __future__ import annotations

import ast
import os
import shutil
from pathlib import Path

import pytest

from conftest import WORKSPACE, run_cmd

PACKAGES = ('ebts_ga', 'ebts_sim')


def declared_entry_points(package: str) -> dict[str, str]:
    """console_scripts of the package's setup.py, name -> 'module:function', read without running it."""
    tree = ast.parse((WORKSPACE / 'src' / package / 'setup.py').read_text())
    entry_points = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.Dict):
            for key, value in zip(node.keys, node.values, strict=True):
                if isinstance(key, ast.Constant) and key.value == 'console_scripts':
                    for elt in value.elts:
                        name, _, target = elt.value.partition('=')
                        entry_points[name.strip()] = target.strip()
    return entry_points


ALL = [(pkg, exe) for pkg in PACKAGES for exe in declared_entry_points(pkg)]


def test_every_package_declares_its_executables():
    assert declared_entry_points('ebts_ga'), 'ebts_ga declares no console scripts'


@pytest.mark.parametrize('package,executable', ALL)
def test_declared_executable_runs_through_ros2_run(package, executable):
    listed = run_cmd(['ros2', 'pkg', 'executables', package])
    assert f'{package} {executable}' in listed.stdout.splitlines()
    result = run_cmd(['ros2', 'run', package, executable, '--help'])
    assert result.returncode == 0, result.stderr
    assert 'usage' in result.stdout.lower()


@pytest.mark.parametrize('package,executable', ALL)
def test_an_installed_executable_imports_its_entry_point_without_looking_up_metadata(package, executable):
    """Its statements are the declared import and call (setuptools' own script scans sys.path's metadata first)."""
    script = WORKSPACE / 'install' / package / 'lib' / package / executable
    shebang, *lines = script.read_text().splitlines()
    assert shebang.startswith('#!') and shebang.endswith('python')
    module, _, function = declared_entry_points(package)[executable].partition(':')
    statements = [line for line in lines if line.strip() and not line.startswith('#')]
    assert statements == [
        'import sys',
        f'from {module} import {function}',
        "if __name__ == '__main__':",
        f'    sys.exit({function}())',
    ], script.read_text()


def test_arguments_and_ros_args_pass_through_untouched():
    result = run_cmd(
        [
            'ros2',
            'run',
            '--prefix',
            'echo',
            'ebts_ga',
            'table',
            'a b',
            '--ros-args',
            '-p',
            'seed:=3',
            '--params-file',
            'x.yaml',
        ]
    )
    assert result.returncode == 0, result.stderr
    path, *rest = result.stdout.split(' ', 1)
    assert path.endswith('/lib/ebts_ga/table') and os.access(path, os.X_OK)
    assert rest == ['a b --ros-args -p seed:=3 --params-file x.yaml\n']


def test_unknown_package_is_answered_like_ros2run():
    result = run_cmd(['ros2', 'run', 'no_such_package_xyz', 'coordinator'])
    assert result.returncode == 1
    assert result.stderr.strip() == "Package 'no_such_package_xyz' not found"


def test_unknown_executable_is_answered_like_ros2run():
    result = run_cmd(['ros2', 'run', 'ebts_ga', 'no_such_executable'])
    assert result.returncode == 1
    assert result.stderr.strip() == 'No executable found'


def test_fallback_is_used_only_without_a_real_ros2():
    ros2 = shutil.which('ros2')
    assert ros2 is not None
    if not Path(ros2).resolve().as_posix().endswith('share/ebts_ga/fallback/bin/ros2'):
        pytest.skip(f'a real ros2 is installed here ({ros2})')
    assert run_cmd(['ros2', '--help']).returncode == 0
