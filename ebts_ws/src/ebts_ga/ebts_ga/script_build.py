"""Build time only (the packages' setup.py): console scripts that import their entry point directly.

Why: setuptools' ``setup.py install`` writes each console script of
``lib/<package>`` as an "EASY-INSTALL-ENTRY-SCRIPT" that looks up its own
distribution with ``importlib.metadata`` before it imports anything: a scan
of every directory of ``sys.path`` and the distribution's metadata, about
0.05 CPU s a start (0.08 s against 0.03 s for ``keygen --help`` on the
2-core machine of docs/performance.md), twice in an ``ebts_sim`` executable,
which starts itself again with glibc's baseline libm. A script that imports
its ``module:function`` and calls it, as pip writes them for a wheel, does
the same thing without the lookup.

The scripts stay where ament_python puts them (``install_scripts`` of
setup.cfg: ``lib/<package>``), with the shebang setuptools chose, and the
``console_scripts`` entry points stay declared, so ``ros2 run``, ``ros2 pkg
executables`` and colcon see nothing else.
"""

from __future__ import annotations

from functools import cached_property
from typing import Any

from setuptools.command.install_scripts import install_scripts

MARKER = '# EASY-INSTALL-ENTRY-SCRIPT'  # the first comment of setuptools' entry-point script


def lean_script(shebang: str, name: str, target: str) -> str:
    """The text of console script ``name`` for entry point ``target`` ('package.module:function')."""
    module, _, function = target.partition(':')
    return (
        f'{shebang}\n'
        f"# console script '{name}' = {target}, written by ebts_ga.script_build (an import, not a metadata lookup)\n"
        'import sys\n'
        '\n'
        f'from {module} import {function}\n'
        '\n'
        "if __name__ == '__main__':\n"
        f'    sys.exit({function}())\n'
    )


class InstallLeanScripts(install_scripts):
    """install_scripts whose entry-point scripts import their function (:func:`lean_script`)."""

    def write_script(self, script_name: str, contents: str, mode: str = 't', *ignored: Any) -> None:
        """Write ``script_name``; an entry-point script of this distribution is replaced by its lean form."""
        shebang, _, rest = contents.partition('\n')
        if script_name in self._targets and MARKER in rest:
            contents = lean_script(shebang, script_name, self._targets[script_name])
        super().write_script(script_name, contents, mode, *ignored)

    @cached_property
    def _targets(self) -> dict[str, str]:
        """The distribution's console scripts: name -> 'module:function' (spaces around ':' removed)."""
        specs = (self.distribution.entry_points or {}).get('console_scripts', [])
        targets = {}
        for spec in [specs] if isinstance(specs, str) else specs:
            name, _, target = spec.partition('=')
            module, _, function = target.partition(':')
            targets[name.strip()] = f'{module.strip()}:{function.strip()}'
        return targets
