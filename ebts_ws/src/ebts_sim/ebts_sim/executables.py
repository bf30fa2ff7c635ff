"""The ebts_sim executables: each starts with glibc's baseline libm (:mod:`portable_libm`), then runs its main.

Only this module's own imports run before the restart, so a restarted
executable pays one interpreter start, not PyBullet's and ROS's imports twice.
"""

from __future__ import annotations

from collections.abc import Callable
from importlib import import_module
from typing import Any

from .portable_libm import restart_with_portable_libm


def _executable(module: str) -> Callable[[], Any]:
    def run() -> Any:
        restart_with_portable_libm()
        return import_module(module).main()

    run.__doc__ = f'{module}.main, in a process that started with the baseline libm.'
    return run


deploy = _executable('ebts_sim.deploy_cli')
evolve = _executable('ebts_sim.evolve_cli')
render = _executable('ebts_sim.render_cli')
replay = _executable('ebts_sim.replay_cli')
worker = _executable('ebts_sim.nodes.worker')
world = _executable('ebts_sim.nodes.world')
