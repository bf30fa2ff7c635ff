"""The ebts_sim executables: each starts with glibc's baseline libm (:mod:`portable_libm`), then runs its main.

Only this module's own imports run before the restart, so a restarted
executable pays one interpreter start, not PyBullet's and ROS's imports twice.
"""

from __future__ import annotations

import ctypes
import os
import sys
from collections.abc import Callable
from importlib import import_module
from typing import Any

from .portable_libm import restart_with_portable_libm


def import_pybullet_quietly() -> None:
    """Import pybullet without the ``pybullet build time: ...`` line its C module prints (on standard error).

    Both output streams point at /dev/null for the import alone, and C stdio is flushed before they come back.
    """
    if 'pybullet' in sys.modules:
        return
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(1), os.dup(2)]
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        os.dup2(devnull, 2)
        import pybullet  # noqa: F401

        ctypes.CDLL(None).fflush(None)
    finally:
        for fd, copy in zip((1, 2), saved, strict=True):
            os.dup2(copy, fd)
            os.close(copy)
        os.close(devnull)


def _executable(module: str) -> Callable[[], Any]:
    def run() -> Any:
        restart_with_portable_libm()
        import_pybullet_quietly()
        return import_module(module).main()

    run.__doc__ = f'{module}.main, in a process that started with the baseline libm.'
    return run


deploy = _executable('ebts_sim.tools.deploy_cli')
evolve = _executable('ebts_sim.tools.evolve_cli')
render = _executable('ebts_sim.tools.render_cli')
replay = _executable('ebts_sim.tools.replay_cli')
worker = _executable('ebts_sim.nodes.worker')
world = _executable('ebts_sim.nodes.world')
