"""Fixtures of the EBTS test suite.

Tests run in a shell that sourced ebts_ws/install/setup.bash (scripts/test.sh
does that). Every test that starts ROS processes gets its own ROS_DOMAIN_ID
and the loopback-only DDS profile, and stops only the processes it started.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import shutil
import subprocess
import sys
import tempfile
from collections import deque
from collections.abc import Iterator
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
from support import cpu_use, system_ros_build  # noqa: E402
from support.processes import ProcessGroup  # noqa: E402
from support.references import DIRECTORY_ENV, prefetch, stop_helper, unmarked  # noqa: E402
from support.shared_memory import clean_shared_memory  # noqa: E402

# domain ids of the last tests: a test must not inherit the domain (and any stray participant) of a recent one
RECENT_DOMAINS: deque[int] = deque(maxlen=LAST_ID - FIRST_ID)


SESSION_ENV = 'EBTS_TEST_SESSION_DIR'  # what the test processes of one session share (pytest-xdist runs several)


def _controls_session(config) -> bool:
    """Whether this is the process that started the session (not one of pytest-xdist's workers)."""
    return not hasattr(config, 'workerinput')


def pytest_sessionstart(session):
    clean_shared_memory()  # what an earlier, killed session left


CPU_SUMMARY: list[str] = []  # read before the session's directory goes, written in the terminal summary


def pytest_sessionfinish(session, exitstatus):
    stop_helper()
    system_ros_build.stop()
    clean_shared_memory()
    if _controls_session(session.config):
        CPU_SUMMARY[:] = cpu_use.summary(Path(os.environ[SESSION_ENV]) / 'cpu')
        shutil.rmtree(os.environ[SESSION_ENV], ignore_errors=True)


@contextlib.contextmanager
def machine_share(alone: bool) -> Iterator[None]:
    """Hold the machine shared with the other test processes of the session, or, ``alone``, to itself.

    A reader-writer lock over two files: everyone passes the turnstile, so a
    test that waits to run alone stops new tests from starting meanwhile.
    """
    directory = Path(os.environ[SESSION_ENV])
    with open(directory / 'turnstile', 'a') as turnstile, open(directory / 'machine', 'a') as machine:
        fcntl.flock(turnstile, fcntl.LOCK_EX)
        try:
            fcntl.flock(machine, fcntl.LOCK_EX if alone else fcntl.LOCK_SH)
        finally:
            fcntl.flock(turnstile, fcntl.LOCK_UN)
        try:
            yield
        finally:
            fcntl.flock(machine, fcntl.LOCK_UN)


@pytest.hookimpl(hookwrapper=True, tryfirst=True)  # outermost: the wait is not part of the test's timeout
def pytest_runtest_protocol(item, nextitem):
    with machine_share(alone=item.get_closest_marker('alone') is not None):
        with cpu_use.measured(Path(os.environ[SESSION_ENV]) / 'cpu', item.nodeid):
            yield


def pytest_terminal_summary(terminalreporter):
    for line in CPU_SUMMARY:
        terminalreporter.write_line(line)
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


# Tests that measure shares of the CPU or heartbeat gaps, or look at every process, shared-memory file or
# domain reservation on the machine: no other test runs beside them. The collection puts them first and
# the longest files after them, so that the two processes end about together; scripts/test.sh passes
# --no-loadscope-reorder, without which pytest-xdist would hand out the files with the most tests first.
ALONE = (
    'tests/workspace/test_suite_hygiene.py',
    'tests/distributed/test_shares_by_speed.py',
    'tests/distributed/test_worker_liveness.py',
    'tests/ebts_ga/ros/test_domains.py',
)
LONGEST_FIRST = (
    'tests/workspace/test_readme_commands.py',
    'tests/distributed/test_runs.py',
    'tests/deployment/test_deploy.py',
    'tests/distributed/test_campaign.py',
    'tests/distributed/test_bad_answers.py',
    'tests/bag_tools/test_play_and_replay.py',
    'tests/workspace/test_ros2_graph.py',
    'tests/distributed/test_campaign_report.py',
    'tests/ebts_sim/test_evaluation_skipping.py',
    'tests/distributed/test_signed_traffic.py',
)


# Last: the system-ROS build runs in the background from the session's start, and its test waits for it
# (support/system_ros_build.py), so it comes when the build has had the idle cores of the whole session.
LAST = (system_ros_build.TEST,)


def _rank(item) -> int:
    path = item.nodeid.split('::')[0]
    for rank, file in enumerate(ALONE + LONGEST_FIRST):
        if path == file:
            return rank
    return len(ALONE + LONGEST_FIRST) + (path in LAST)


def pytest_collection_modifyitems(config, items):
    items.sort(key=_rank)  # stable: each file keeps its own order
    for item in items:
        if item.nodeid.startswith(ALONE):
            item.add_marker(pytest.mark.alone)
        # a test that starts processes in its own ROS domain is a multi-process test
        if {'procs', 'ros_env'} & set(getattr(item, 'fixturenames', ())) or item.nodeid.startswith(STARTS_PROCESSES):
            item.add_marker(pytest.mark.processes)
        if item.nodeid.startswith(SLOW):
            item.add_marker(pytest.mark.slow)


def pytest_collection_finish(session):
    if session.config.option.collectonly:  # nothing will run: nothing to compute or build beside it
        return
    # the reference runs of the selected tests, computed beside the tests in the order they will be asked for
    for item in session.items:
        for mark in item.iter_markers('reference'):
            prefetch(*mark.args, **mark.kwargs)
    # the system-ROS build, made on the cores the tests leave idle until its test (collected last) checks it
    if any(item.nodeid.startswith(system_ros_build.TEST) for item in session.items):
        system_ros_build.start(Path(os.environ[SESSION_ENV]), REPO)


def pytest_configure(config):
    config.addinivalue_line(
        'markers', 'reference(seed, generations, agents=2, population=10, task=...): an in-process run the test checks'
    )
    config.addinivalue_line('markers', 'processes: starts ROS nodes or other processes (set for procs and ros_env)')
    config.addinivalue_line('markers', 'alone: no other test runs meanwhile (set for the files in ALONE)')
    if 'ebts_ga' not in os.environ.get('AMENT_PREFIX_PATH', ''):
        raise pytest.UsageError(
            'the EBTS workspace is not sourced: run scripts/test.sh, or source ebts_ws/install/setup.bash first'
        )
    if not started_portable():
        # In-process evaluations must have the workers' bits: pytest starts again with glibc's baseline libm,
        # as they do (portable_libm), its output back on the terminal first.
        config.pluginmanager.getplugin('capturemanager').stop_global_capturing()
        restart_with_portable_libm()
    if _controls_session(config):  # the workers pytest-xdist starts after this inherit it
        session = Path(tempfile.mkdtemp(prefix='ebts-tests-'))
        (session / 'references').mkdir()
        os.environ[SESSION_ENV] = str(session)
        os.environ[DIRECTORY_ENV] = str(session / 'references')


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
