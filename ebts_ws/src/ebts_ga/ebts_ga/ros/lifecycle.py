"""Starting and stopping EBTS nodes the same way: Ctrl-C and SIGTERM end them cleanly.

rclpy's own signal handlers are not installed; SIGINT and SIGTERM set a stop
event instead, which each node's loop checks, so a node can finish what must
be finished (close its record, stop its workers) and exit with status 0.
"""
from __future__ import annotations

import signal
import threading

import rclpy
from rclpy.signals import SignalHandlerOptions


def init_without_signal_handlers(args=None) -> threading.Event:
    """rclpy.init without rclpy's signal handling; returns the stop event SIGINT/SIGTERM set."""
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    stop = threading.Event()

    def handler(signum, frame):
        stop.set()

    signal.signal(signal.SIGINT, handler)
    signal.signal(signal.SIGTERM, handler)
    return stop


def wants_help(argv: list[str]) -> bool:
    """True when the user asked for ``--help``/``-h`` before any ``--ros-args``."""
    own = argv[1:argv.index('--ros-args')] if '--ros-args' in argv else argv[1:]
    return '-h' in own or '--help' in own
