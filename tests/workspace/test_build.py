"""Sourcing the built workspace prepares a bare shell (the build from the sources alone: test_system_ros.py)."""

from __future__ import annotations

import importlib.util
import os
import struct
import subprocess
from pathlib import Path

import pytest

from conftest import REPO, WORKSPACE, run_cmd
from support.processes import bare_environment


def test_sourcing_the_workspace_alone_prepares_a_bare_shell():
    script = (
        f'source {WORKSPACE}/install/setup.bash && '
        'python3 -c "import rclpy, ebts_msgs.msg, ebts_ga, ebts_sim, numpy, pybullet;'
        ' import os; print(os.environ[\'FASTRTPS_DEFAULT_PROFILES_FILE\'])" && '
        'command -v ros2'
    )
    result = subprocess.run(
        ['bash', '-c', script], env=bare_environment(), capture_output=True, text=True, timeout=60, cwd=REPO
    )
    assert result.returncode == 0, result.stderr
    profile, ros2 = result.stdout.split()
    assert profile.endswith('share/ebts_ga/config/fastdds_loopback.xml') and os.path.isfile(profile)
    assert ros2.endswith('/ros2')


@pytest.mark.parametrize('setting', ['EBTS_DDS_LOOPBACK=0', 'EBTS_DDS_PEERS=10.0.0.1,10.0.0.2'])
def test_loopback_profile_can_be_switched_off(setting):
    script = (
        f'{setting} source {WORKSPACE}/install/setup.bash && echo "profile=${{FASTRTPS_DEFAULT_PROFILES_FILE:-none}}"'
    )
    result = subprocess.run(['bash', '-c', script], env=bare_environment(), capture_output=True, text=True, timeout=60)
    assert result.stdout.strip() == 'profile=none', result.stderr


def test_setup_is_idempotent_and_quick_the_second_time():
    result = run_cmd(['bash', str(REPO / 'scripts' / 'setup.sh')], timeout=300)
    assert result.returncode == 0, result.stderr
    assert 'requirements up to date' in result.stderr
    assert 'workspace up to date' in result.stderr


def test_every_installed_module_of_ebts_has_its_bytecode_for_its_present_source():
    """setup.sh byte-compiles the install: setuptools does not where PYTHONDONTWRITEBYTECODE is set (as here).

    Without it every process would compile EBTS's modules again at its start. The header of a .pyc names the
    interpreter (its magic number) and the source's modification time and size it was compiled from.
    """
    sources = sorted((WORKSPACE / 'install').glob('ebts_*/lib/python*/site-packages/ebts_*/**/*.py'))
    assert len(sources) > 100, sources
    stale = []
    for source in sources:
        cached = Path(importlib.util.cache_from_source(str(source)))
        stat = source.stat()
        expected = importlib.util.MAGIC_NUMBER + struct.pack('<III', 0, int(stat.st_mtime), stat.st_size)
        if not cached.is_file() or cached.read_bytes()[:16] != expected:
            stale.append(str(source.relative_to(WORKSPACE)))
    assert not stale, stale
