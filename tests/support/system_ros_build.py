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
stops a test process with nothing left to run; kill -9), the build, make and
the compilers die with it, and the test makes the build again itself, in the
foreground: slower, never wrong.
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
class Layout:
    """Where a build is made: the stand-in ROS, EBTS's venv and the copy of the checkout."""

    root: Path

    @property
    def ros(self) -> Path:
        return self.root / 'opt_ros_jazzy'

    @property
    def venv(self) -> Path:
        return self.root / 'venv'

    @property
    def checkout(self) -> Path:
        return self.root / 'ebts'

    @property
    def install(self) -> Path:
        return self.checkout / 'ebts_ws' / 'install'


@dataclass(frozen=True)
class Build(Layout):
    """A build that has ended: setup.sh's exit status and its stderr."""

    returncode: int
    stderr: str


def _prepare(at: Layout, repo: Path) -> tuple[list[str], dict[str, str]]:
    """The stand-in ROS, EBTS's venv as setup.sh makes it on one, a copy of the sources: setup.sh's argv and env."""
    make_system_ros(at.ros, Path(os.environ['VIRTUAL_ENV']))
    # EBTS's own venv as setup.sh makes it on a system ROS (--system-site-packages), holding the EBTS-only
    # packages; its requirements stamp says they are installed, so nothing is downloaded here
    subprocess.run([base_python(), '-m', 'venv', '--system-site-packages', '--without-pip', str(at.venv)], check=True)
    link_ebts_only_packages(Path(os.environ['VIRTUAL_ENV']), at.venv)
    requirements = (repo / 'requirements.txt').read_bytes()
    stamp = hashlib.sha256(requirements + f'ros={at.ros}\n'.encode()).hexdigest()
    (at.venv / '.ebts-requirements.sha256').write_text(stamp + '\n')
    shutil.copytree(repo / 'scripts', at.checkout / 'scripts')
    shutil.copy(repo / 'requirements.txt', at.checkout)
    shutil.copytree(
        repo / 'ebts_ws' / 'src', at.checkout / 'ebts_ws' / 'src', ignore=shutil.ignore_patterns('__pycache__')
    )
    env = {**bare_environment(), 'EBTS_ROS': str(at.ros), 'EBTS_VENV': str(at.venv)}
    return ['bash', str(at.checkout / 'scripts' / 'setup.sh')], env


# The build's session leader: on SIGTERM (sent by the kernel when the test process that started it dies,
# whatever killed it) it kills its whole session, setup.sh, colcon, make and the compilers. The build runs in
# the background so that the shell takes the signal at once, not when the build ends.
LEADER = """
root=$1
shift
trap 'kill -KILL 0' TERM
"$@" 2> "$root/stderr" &
wait $!
echo $? > "$root/rc.part" && mv "$root/rc.part" "$root/rc"
"""


def _in_background() -> None:
    """Between fork and exec: end with the parent, and yield the CPU to every test process."""
    die_with_parent(signal.SIGTERM)  # the leader's trap ends the build's processes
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
        argv, env = _prepare(Layout(root), repo)
    except (OSError, subprocess.SubprocessError) as exc:  # the test reports it
        (root / 'stderr').write_text(f'preparing the build failed: {exc}')
        (root / 'rc').write_text('1')
        return
    _started = subprocess.Popen(
        ['bash', '-c', LEADER, 'build', str(root), *argv],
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
    argv, env = _prepare(Layout(fallback), repo)
    done = subprocess.run(argv, env=env, capture_output=True, text=True, timeout=BUILD_TIMEOUT_S)
    return Build(fallback, done.returncode, done.stderr)
