"""Fixtures of the EBTS test suite.

Tests run in a shell that sourced ebts_ws/install/setup.bash (scripts/test.sh
does that). Every test that starts ROS processes gets its own ROS_DOMAIN_ID
and the loopback-only DDS profile, and stops only the processes it started.
"""

from __future__ import annotations

import os
import subprocess
import sys
from collections import deque
from pathlib import Path

import pytest
from hypothesis import settings

# Property tests: no per-example deadline (shared, noisy machines) and a fixed
# derivation of examples, so a CI run is reproducible.
settings.register_profile('ebts', deadline=None, derandomize=True, print_blob=True)
settings.load_profile('ebts')

REPO = Path(__file__).resolve().parents[1]
WORKSPACE = REPO / 'ebts_ws'
sys.path.insert(0, str(Path(__file__).resolve().parent))

from ebts_ga.child_processes import die_with_parent  # noqa: E402
from ebts_ga.ros.domains import FIRST_ID, LAST_ID, reserved_domain_id  # noqa: E402
from ebts_sim.portable_libm import restart_with_portable_libm, started_portable  # noqa: E402
from support.processes import ProcessGroup  # noqa: E402
from support.references import prefetch, stop_helper, unmarked  # noqa: E402
from support.shared_memory import clean_shared_memory  # noqa: E402

# domain ids of the last tests: a test must not inherit the domain (and any stray participant) of a recent one
RECENT_DOMAINS: deque[int] = deque(maxlen=LAST_ID - FIRST_ID)


def pytest_sessionstart(session):
    clean_shared_memory()  # what an earlier, killed session left


def pytest_sessionfinish(session, exitstatus):
    stop_helper()
    clean_shared_memory()


def pytest_terminal_summary(terminalreporter):
    if unmarked():  # correct, only slower: name them in the test's reference marks
        terminalreporter.write_line(f'reference runs asked for without a mark: {unmarked()}')


# Tests that start processes other than through procs and ros_env (ros2 run commands, builds, players), and
# in-process tests of more than about 5 s: node id prefixes. scripts/test.sh --quick leaves both out.
STARTS_PROCESSES = (
    'tests/distributed/',
    'tests/deployment/',
    'tests/bag_tools/test_bag_verbs.py',
    'tests/bag_tools/test_convert_and_reindex.py',
    'tests/bag_tools/test_full_disk.py',
    'tests/bag_tools/test_play_and_replay.py',
    'tests/workspace/test_entry_errors.py',
    'tests/workspace/test_ros2_run.py',
    'tests/workspace/test_ros_roundtrip.py',
    'tests/workspace/test_suite_hygiene.py',
    'tests/workspace/test_system_ros.py',
)
SLOW = (
    'tests/ebts_sim/test_batch_and_history.py',
    'tests/ebts_sim/test_host_independence.py',
    'tests/ebts_sim/test_pictures_and_evolve.py',
    'tests/ebts_sim/test_physics_fingerprint.py',
    'tests/ebts_sim/test_hand.py::test_identical_alone_batched_and_after_other_work',
    'tests/ebts_sim/test_evaluation_skipping.py::test_every_fitness_of_every_generation_is_the_simulated_one',
    'tests/ebts_sim/test_evaluation_skipping.py::test_each_batch_runs_in_a_new_world_of_its_own_arenas',
    'tests/ebts_sim/test_evaluation_skipping.py::test_an_evaluation_is_bit_identical_in_any_arena_slot',
)


def pytest_collection_modifyitems(config, items):
    for item in items:
        # a test that starts processes in its own ROS domain is a multi-process test
        if {'procs', 'ros_env'} & set(getattr(item, 'fixturenames', ())) or item.nodeid.startswith(STARTS_PROCESSES):
            item.add_marker(pytest.mark.processes)
        if item.nodeid.startswith(SLOW):
            item.add_marker(pytest.mark.slow)


def pytest_collection_finish(session):
    # the reference runs of the selected tests, computed beside the tests in the order they will be asked for
    for item in session.items:
        for mark in item.iter_markers('reference'):
            prefetch(*mark.args, **mark.kwargs)


def pytest_configure(config):
    config.addinivalue_line(
        'markers', 'reference(seed, generations, agents=2, population=10, task=...): an in-process run the test checks'
    )
    config.addinivalue_line('markers', 'processes: starts ROS nodes or other processes (set for procs and ros_env)')
    if 'ebts_ga' not in os.environ.get('AMENT_PREFIX_PATH', ''):
        raise pytest.UsageError(
            'the EBTS workspace is not sourced: run scripts/test.sh, or source ebts_ws/install/setup.bash first'
        )
    if not started_portable():
        # In-process evaluations must have the workers' bits: pytest starts again with glibc's baseline libm,
        # as they do (portable_libm), its output back on the terminal first.
        config.pluginmanager.getplugin('capturemanager').stop_global_capturing()
        restart_with_portable_libm()


@pytest.fixture
def ros_env(tmp_path):
    """Environment for ROS subprocesses: own domain id, loopback DDS, own logs; dead shared memory removed after."""
    with reserved_domain_id() as domain:
        assert domain not in RECENT_DOMAINS, f'domain {domain} was given to one of the last {len(RECENT_DOMAINS)} tests'
        RECENT_DOMAINS.append(domain)
        env = dict(os.environ)
        env['ROS_DOMAIN_ID'] = str(domain)
        env['ROS_LOG_DIR'] = str(tmp_path / 'ros_log')
        env['PYTHONUNBUFFERED'] = '1'
        assert env.get('FASTRTPS_DEFAULT_PROFILES_FILE', '').endswith('fastdds_loopback.xml'), (
            'tests need the loopback DDS profile (EBTS_DDS_LOOPBACK must not be 0)'
        )
        yield env
    clean_shared_memory()  # what processes killed with -9 (by the test, or by procs) left behind


@pytest.fixture
def procs(ros_env, tmp_path):
    """Start processes in the test's domain; all are stopped at teardown (ros_env then removes dead shared memory)."""
    group = ProcessGroup(ros_env, tmp_path)
    yield group
    group.stop_all()


def run_cmd(argv, env=None, timeout=60, **kwargs) -> subprocess.CompletedProcess:
    """Run a command to completion, capturing text output; it dies with the test process, whatever kills it."""
    return subprocess.run(
        argv, env=env, capture_output=True, text=True, timeout=timeout, preexec_fn=die_with_parent, **kwargs
    )
