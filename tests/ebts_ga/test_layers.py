"""Layers point one way: ebts_sim -> ebts_ga -> ebts_msgs; the core imports neither ROS nor PyBullet."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from ebts_ga.core import COLLECTIVE
from support.imports import imported_modules

SRC = Path(__file__).resolve().parents[2] / 'ebts_ws' / 'src'
EBTS_GA = SRC / 'ebts_ga' / 'ebts_ga'


def top(name: str) -> str:
    return name.split('.')[0]


def test_the_scan_sees_imports():
    # the scan itself must find what is there, or the tests below would pass vacuously
    modules = imported_modules(EBTS_GA)
    assert 'ebts_ga.core.tasks.params' in modules['ebts_ga/core/tasks/scoring.py']
    assert 'rclpy.qos' in modules['ebts_ga/ros/interfaces.py']
    assert 'ebts_msgs.msg' in modules['ebts_ga/nodes/coordinator.py']


def test_ebts_ga_never_imports_ebts_sim():
    offenders = {f: sorted(n for n in names if top(n) == 'ebts_sim') for f, names in imported_modules(EBTS_GA).items()}
    assert {f: n for f, n in offenders.items() if n} == {}


def test_the_core_imports_no_ros_no_physics_and_nothing_outside_itself():
    allowed_outside = {
        'numpy',
        'math',
        're',
        'json',
        'os',
        'dataclasses',
        'pathlib',
        'typing',
        'collections',
        '__future__',
        'functools',
        'itertools',
    }
    bad = {}
    for f, names in imported_modules(EBTS_GA).items():
        if not f.startswith('ebts_ga/core/'):
            continue
        outside = {n for n in names if top(n) != 'ebts_ga' and top(n) not in allowed_outside}
        above_core = {n for n in names if top(n) == 'ebts_ga' and not n.startswith('ebts_ga.core')}
        if outside or above_core:
            bad[f] = sorted(outside | above_core)
    assert bad == {}


def test_topic_registry_imports_only_qos_types_and_topic_names_import_nothing():
    modules = imported_modules(EBTS_GA)
    assert modules['ebts_ga/ros/interfaces.py'] == {
        '__future__',
        'dataclasses',
        'rclpy.qos',
        'ebts_ga.ros.topic_names',
    }
    assert modules['ebts_ga/ros/topic_names.py'] == {'__future__'}  # the bag tools read bags by them without ROS


@pytest.mark.parametrize(
    'module,forbidden',
    [
        ('ebts_ga.nodes.coordinator', ('pybullet', 'ebts_sim')),
        ('ebts_ga.nodes.agent', ('pybullet', 'ebts_sim', 'mcap', 'ebts_ga.recording')),  # it runs on a robot
        # (rclpy itself loads yaml, so only the recorder's own dependencies can be absent)
        ('ebts_ga.ros.interfaces', ('mcap', 'ebts_ga.recording', 'pybullet', 'ebts_sim')),
        ('ebts_ga.core', ('rclpy', 'pybullet', 'ebts_msgs', 'ebts_sim', 'mcap')),
    ],
)
def test_importing_loads_nothing_from_a_lower_layer(module, forbidden):
    code = (
        f'import sys, {module}; '
        f'print(sorted(m for m in sys.modules if any(m == f or m.startswith(f + ".") for f in {forbidden!r})))'
    )
    result = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == '[]'


@pytest.mark.parametrize(
    'module', ['ebts_ga.nodes.coordinator', 'ebts_ga.nodes.agent', 'ebts_sim.nodes.worker', 'ebts_sim.nodes.world']
)
def test_a_node_starts_without_the_libraries_of_its_last_outputs(module):
    # matplotlib (the fitness plot) costs over half a second to import: paid when written; sympy is never imported
    code = f'import sys, {module}; print(sorted({{m.split(".")[0] for m in sys.modules}} & {{"sympy", "matplotlib"}}))'
    result = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == '[]'


def test_writing_rules_imports_no_sympy():
    # the minimiser is EBTS's own (core.sum_of_products): sympy's import alone took about 0.35 CPU s per finished run
    code = (
        'import sys, numpy as np; from ebts_ga.core import COLLECTIVE, BehaviorTable, readable_rules; '
        'genome = np.random.default_rng(1).integers(0, 2, COLLECTIVE.genome_length); '
        'rules = readable_rules(BehaviorTable(COLLECTIVE, genome)); '
        'print(len(rules), "sympy" in sys.modules)'
    )
    result = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    assert result.stdout.split() == [str(len(COLLECTIVE.actuators.fields)), 'False']
