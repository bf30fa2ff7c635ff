"""The shared ``main`` of EBTS nodes: ``--help``, one-line errors, and a clean end on Ctrl-C and SIGTERM.

rclpy's own signal handlers are not installed; SIGINT and SIGTERM set a stop
event instead, which each node's loop checks, so a node can finish what must
be finished (close its record, stop its workers) and exit with status 0.
"""

from __future__ import annotations

import signal
import sys
import threading
import time
from collections.abc import Callable

import rclpy
from rclpy._rclpy_pybind11 import RCLError, UnknownROSArgsError
from rclpy.executors import Executor
from rclpy.signals import SignalHandlerOptions

from ..cli import fail
from . import dds_profile


def init_without_signal_handlers(args: list[str] | None = None) -> threading.Event:
    """rclpy.init without rclpy's signal handling; returns the stop event SIGINT/SIGTERM set.

    The EBTS_DDS_PEERS profile, if asked for, is put in place first (DdsSettingsError if it cannot be).
    """
    dds_profile.apply()
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    stop = threading.Event()

    def handler(signum: int, frame: object) -> None:
        stop.set()

    signal.signal(signal.SIGINT, handler)
    signal.signal(signal.SIGTERM, handler)
    return stop


def wants_help(argv: list[str]) -> bool:
    """True when the user asked for ``--help``/``-h``, before or after ``--ros-args`` (rcl has no such flag)."""
    return '-h' in argv[1:] or '--help' in argv[1:]


def node_main(
    prog: str,
    usage: str,
    argv: list[str] | None,
    run: Callable[[threading.Event], int],
    errors: tuple[type[BaseException], ...],
) -> int:
    """The shared ``main`` of EBTS nodes: ``--help``, rclpy without its signal handlers, one-line errors.

    ``run(stop_event)`` creates the node, spins it until done or stopped and
    destroys it; it returns the exit status. An exception of ``errors`` (bad
    parameters, say) becomes ``<prog>: error: ...`` on stderr and status 2.
    """
    argv = list(sys.argv if argv is None else argv)
    if wants_help(argv):
        print(usage)
        return 0
    try:
        stop = init_without_signal_handlers(args=argv)
    except RCLError as exc:  # malformed --ros-args: rcl says which, with a source location we leave out
        return fail(prog, str(exc).split(', at /')[0], 2)
    except UnknownROSArgsError as exc:  # e.g. a flag rcl does not know after --ros-args
        return fail(prog, f'{exc} (`--help` shows the usage)', 2)
    except dds_profile.DdsSettingsError as exc:
        return fail(prog, exc, 2)
    try:
        return run(stop)
    except errors as exc:
        return fail(prog, exc, 2)
    finally:
        rclpy.try_shutdown()


def frame_executor() -> Executor:
    """The executor of the nodes that take a message per agent and frame: the world, the agents, deploy's recorder.

    rclpy's EventsExecutor waits for its callbacks in C++, where the
    SingleThreadedExecutor rebuilds a wait set of every entity in Python on
    each spin; a 4-agent lockstep deployment took 22-33 % less CPU with it
    (docs/performance-log.md, "2026-12-24 (eighth session)").
    """
    from rclpy.experimental import EventsExecutor

    return EventsExecutor()


def spin_until(executor: Executor, done: Callable[[], bool], timeout: float, stop: threading.Event) -> bool:
    """Spin ``executor`` until ``done()`` (True), the timeout or the stop event (False)."""
    deadline = time.monotonic() + timeout
    while not done():
        if stop.is_set() or time.monotonic() > deadline:
            return False
        executor.spin_once(timeout_sec=0.005)
    return True
