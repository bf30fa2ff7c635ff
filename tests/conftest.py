"""Fixtures of the EBTS test suite.

Tests run in a shell that sourced ebts_ws/install/setup.bash (scripts/test.sh
does that). Every test that starts ROS processes gets its own ROS_DOMAIN_ID
and the loopback-only DDS profile, and stops only the processes it started.
"""

from __future__ import annotations

import os
import subprocess
import sys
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

from ebts_ga.ros.domains import reserved_domain_id  # noqa: E402
from support.processes import ProcessGroup  # noqa: E402


def pytest_configure(config):
    if 'ebts_ga' not in os.environ.get('AMENT_PREFIX_PATH', ''):
        raise pytest.UsageError(
            'the EBTS workspace is not sourced: run scripts/test.sh, or source ebts_ws/install/setup.bash first'
        )


@pytest.fixture
def ros_env(tmp_path):
    """Environment for ROS subprocesses: own domain id, loopback DDS, own logs."""
    with reserved_domain_id() as domain:
        env = dict(os.environ)
        env['ROS_DOMAIN_ID'] = str(domain)
        env['ROS_LOG_DIR'] = str(tmp_path / 'ros_log')
        env['PYTHONUNBUFFERED'] = '1'
        assert env.get('FASTRTPS_DEFAULT_PROFILES_FILE', '').endswith('fastdds_loopback.xml'), (
            'tests need the loopback DDS profile (EBTS_DDS_LOOPBACK must not be 0)'
        )
        yield env


@pytest.fixture
def procs(ros_env, tmp_path):
    """Start processes in the test's ROS domain; all are stopped at teardown."""
    group = ProcessGroup(ros_env, tmp_path)
    yield group
    group.stop_all()


def run_cmd(argv, env=None, timeout=60, **kwargs) -> subprocess.CompletedProcess:
    """Run a command to completion, capturing text output."""
    return subprocess.run(argv, env=env, capture_output=True, text=True, timeout=timeout, **kwargs)
