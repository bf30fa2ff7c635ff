"""From the sources alone, a build on a system ROS 2 Jazzy (a stand-in of /opt/ros/jazzy) gives a working workspace."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

from conftest import REPO, SESSION_ENV
from support import system_ros_build
from support.processes import bare_environment


# The build runs in the background from the session's start (support/system_ros_build.py); this test, collected
# last, waits for it. In the foreground it took 133-241 s in the suites of 2026-12-24, over 300 s beside the
# README test.
@pytest.mark.timeout(1800)
def test_a_build_on_a_system_ros_names_the_venv_in_its_shebangs_and_its_nodes_run(tmp_path):
    built = system_ros_build.wait(Path(os.environ[SESSION_ENV]), REPO, fallback=tmp_path / 'build')
    ros, venv, install = built.ros, built.venv, built.install
    assert built.returncode == 0, built.stderr[-4000:]
    assert 'requirements up to date' in built.stderr
    # a build from the sources alone (this suite's other tests use the workspace as it was built)
    for package in ('ebts_msgs', 'ebts_ga', 'ebts_sim'):
        assert (install / package / 'share' / package / 'package.xml').is_file()
    assert list((install / 'ebts_msgs').rglob('_genome.py')), 'no Python code was generated for ebts_msgs/Genome'
    for package, executable in (('ebts_ga', 'coordinator'), ('ebts_sim', 'worker'), ('ebts_sim', 'evolve')):
        shebang = (install / package / 'lib' / package / executable).read_text().splitlines()[0]
        assert shebang == f'#!{venv}/bin/python', shebang

    script = (
        f'source {ros / "setup.bash"} && source {install}/setup.bash && command -v ros2 && '
        'python3 -c "import pybullet, mcap, rclpy; print(pybullet.__file__); print(rclpy.__file__)" && '
        f'ros2 run ebts_sim evolve --generations 2 --population 4 --seed 1 --no-progress --output-dir {tmp_path}/runs'
    )
    ran = subprocess.run(['bash', '-c', script], env=bare_environment(), capture_output=True, text=True, timeout=300)
    assert ran.returncode == 0, ran.stdout[-2000:] + ran.stderr[-3000:]
    ros2, pybullet_file, rclpy_file = ran.stdout.splitlines()[:3]
    assert ros2 == f'{ros}/bin/ros2'  # the system's ros2, not EBTS's fallback
    assert pybullet_file.startswith(f'{venv}/') and rclpy_file.startswith(f'{ros}/')
    assert (tmp_path / 'runs' / 'best_table.json').is_file() and (tmp_path / 'runs' / 'history.csv').is_file()
