"""The system-ROS build of tests/workspace/test_system_ros.py, made in the background from the session's start.

The build (``scripts/setup.sh`` on a stand-in of /opt/ros/jazzy, from a copy
of the sources: mostly the C and C++ code generated for ebts_msgs) costs
70-80 CPU s, and the test that checks it needs nothing else of the session.
So the first test process that collects that test starts the build when its
collection ends, at nice 19: it takes the cores the tests leave idle (they
wait for DDS discovery, timeouts and each other about a sixth of the time on
2 cores) instead of a test process's turn. The test, collected last, waits
for the build's exit status and then checks what it left.

If the process that started the build ends before the build does (pytest-xdist
stops a test process with nothing left to run), the build dies with it and
the test makes it again itself, in the foreground: slower, never wrong.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import shutil
import signal
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path

from ebts_ga.child_processes import die_with_parent

from .processes import bare_environment
from .system_ros import base_python, link_ebts_only_packages, make_system_ros

TEST = 'tests/workspace/test_system_ros.py'
BUILD_NICE = 19  # below the reference helper (nice 10) and every test
BUILD_TIMEOUT_S = 900.0  # the foreground build's bound; a background one may also wait for idle cores
POLL_S = 0.5


@dataclass(frozen=True)
class Build:
    """Where a build was made, and what setup.sh left: its exit status and its stderr."""

    root: Path
    returncode: int
    stderr: str

    @property
    def ros(self) -> Path:
        return self.root / 'opt_ros_jazzy'

    @property
    def venv(self) -> Path:
        return self.root / 'venv'

    @property
    def install(self) -> Path:
        return self.root / 'ebts' / 'ebts_ws' / 'install'


def _prepare(root: Path, repo: Path) -> tuple[list[str], dict[str, str]]:
    """The stand-in ROS, EBTS's venv as setup.sh makes it on one, a copy of the sources: setup.sh's argv and env."""
    ros = root / 'opt_ros_jazzy'
    make_system_ros(ros, Path(os.environ['VIRTUAL_ENV']))
    # EBTS's own venv as setup.sh makes it on a system ROS (--system-site-packages), holding the EBTS-only
    # packages; its requirements stamp says they are installed, so nothing is downloaded here
    venv = root / 'venv'
    subprocess.run([base_python(), '-m', 'venv', '--system-site-packages', '--without-pip', str(venv)], check=True)
    link_ebts_only_packages(Path(os.environ['VIRTUAL_ENV']), venv)
    requirements = (repo / 'requirements.txt').read_bytes()
    stamp = hashlib.sha256(requirements + f'ros={ros}\n'.encode()).hexdigest()
    (venv / '.ebts-requirements.sha256').write_text(stamp + '\n')
    checkout = root / 'ebts'
    shutil.copytree(repo / 'scripts', checkout / 'scripts')
    shutil.copy(repo / 'requirements.txt', checkout)
    shutil.copytree(
        repo / 'ebts_ws' / 'src', checkout / 'ebts_ws' / 'src', ignore=shutil.ignore_patterns('__pycache__')
    )
    env = {**bare_environment(), 'EBTS_ROS': str(ros), 'EBTS_VENV': str(venv)}
    return ['bash', str(checkout / 'scripts' / 'setup.sh')], env


def _in_background() -> None:
    """Between fork and exec: die with the parent, and yield the CPU to every test process."""
    die_with_parent()
    os.nice(BUILD_NICE)
    # In a session of its own the build is a scheduler autogroup of its own, which would share the CPU
    # equally with the session of the tests whatever its nice value (it did, on 2026-12-24): the group's
    # nice value is the one that counts.
    with contextlib.suppress(OSError):  # a kernel without autogroups
        Path('/proc/self/autogroup').write_text(str(BUILD_NICE))


_started: subprocess.Popen | None = None


def start(session: Path, repo: Path) -> None:
    """Start the build in ``session``/system_ros unless another test process of the session already did."""
    global _started
    root = session / 'system_ros'
    part = session / f'system_ros.{os.getpid()}'
    part.mkdir()
    (part / 'owner').write_text(str(os.getpid()))
    try:
        part.rename(root)  # atomic, with its owner: the first process to get there owns the build
    except OSError:
        shutil.rmtree(part)
        return
    try:
        argv, env = _prepare(root, repo)
    except (OSError, subprocess.SubprocessError) as exc:  # the test reports it
        (root / 'stderr').write_text(f'preparing the build failed: {exc}')
        (root / 'rc').write_text('1')
        return
    script = f'"$@" 2> {root}/stderr; echo $? > {root}/rc.part && mv {root}/rc.part {root}/rc'
    _started = subprocess.Popen(
        ['bash', '-c', script, 'build', *argv],
        env=env,
        stdout=subprocess.DEVNULL,
        preexec_fn=_in_background,
        start_new_session=True,  # its own process group: stop() ends make and the compilers with it
    )


def stop() -> None:
    """End a build this process started that is still running (the session is over)."""
    global _started
    if _started is not None and _started.poll() is None:
        os.killpg(_started.pid, signal.SIGKILL)
        _started.wait()
    _started = None


def _owner_gone(root: Path) -> bool:
    try:
        os.kill(int((root / 'owner').read_text()), 0)
    except (OSError, ValueError):  # no such process, or no owner written: none will build
        return True
    return False


def wait(session: Path, repo: Path, fallback: Path) -> Build:
    """The session's build once it has ended; one made in ``fallback`` now if the session's cannot end."""
    root = session / 'system_ros'
    deadline = time.monotonic() + BUILD_TIMEOUT_S
    while not (root / 'rc').is_file() and not _owner_gone(root) and time.monotonic() < deadline:
        time.sleep(POLL_S)
    if (root / 'rc').is_file():
        return Build(root, int((root / 'rc').read_text()), (root / 'stderr').read_text())
    argv, env = _prepare(fallback, repo)
    done = subprocess.run(argv, env=env, capture_output=True, text=True, timeout=BUILD_TIMEOUT_S)
    return Build(fallback, done.returncode, done.stderr)
