"""A stand-in for a system ROS 2 Jazzy install (/opt/ros/jazzy), made from the ROS wheels of this venv.

A real system install has ROS's Python packages in a prefix that its
``setup.bash`` puts on PYTHONPATH, its libraries on LD_LIBRARY_PATH, its
prefix on AMENT_PREFIX_PATH, ``ros2`` and ``colcon`` on PATH with the
*system* interpreter in their shebangs, and ROS_DISTRO set. The stand-in
has the same: a prefix whose site-packages links every distribution of this
venv except the ones only EBTS needs (those must come from EBTS's own venv,
as on a real system), the wheels' share/ and lib/ trees, ``ros2`` and
``colcon`` scripts run by the base interpreter, and a ``setup.bash``
exporting what the real one exports. Nothing is downloaded.
"""

from __future__ import annotations

import sys
from importlib import metadata
from pathlib import Path

EBTS_ONLY = ('pybullet', 'mcap', 'rosbags', 'tqdm')  # the system prefix must not provide these
SITE = f'lib/python{sys.version_info.major}.{sys.version_info.minor}/site-packages'

ROS2 = '''#!{python}
"""ros2 of the stand-in: `ros2 run PKG EXECUTABLE [ARGS]`, found through the ament index as the real one does."""
import os
import sys

from ament_index_python.packages import PackageNotFoundError, get_package_prefix

if len(sys.argv) < 4 or sys.argv[1] != 'run':
    sys.exit('usage: ros2 run <package> <executable> [args]')
try:
    prefix = get_package_prefix(sys.argv[2])
except PackageNotFoundError:
    sys.exit(f"Package '{{sys.argv[2]}}' not found")
path = os.path.join(prefix, 'lib', sys.argv[2], sys.argv[3])
os.execv(path, [path, *sys.argv[4:]])
'''

COLCON = '''#!{python}
import sys

from colcon_core.command import main

sys.exit(main())
'''

SETUP = '''# stand-in of /opt/ros/jazzy/setup.bash: what the real one exports
export ROS_DISTRO=jazzy
export ROS_VERSION=2
export ROS_PYTHON_VERSION=3
export AMENT_PREFIX_PATH="{prefix}${{AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}}"
export CMAKE_PREFIX_PATH="{prefix}${{CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}}"
export PYTHONPATH="{prefix}/{site}${{PYTHONPATH:+:$PYTHONPATH}}"
export LD_LIBRARY_PATH="{libs}${{LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}}"
export PATH="{prefix}/bin${{PATH:+:$PATH}}"
export _ROS_WHEELS_BOOTSTRAP_COMPLETE=1  # the wheels' own guard (a real install has no such bootstrapper)
'''


def base_python() -> str:
    """The interpreter the venv was made from: the stand-in's "system" Python."""
    return str(Path(sys.base_prefix) / 'bin' / f'python{sys.version_info.major}.{sys.version_info.minor}')


def _top_level_names(dist: metadata.Distribution) -> set[str]:
    names = set()
    for file in dist.files or []:
        parts = Path(file).parts
        if parts and not parts[0].startswith('..'):
            names.add(parts[0])
    return names


def make_system_ros(prefix: Path, venv: Path) -> Path:
    """Build the stand-in prefix from ``venv``'s ROS wheels; returns the path of its setup.bash."""
    site = venv / SITE
    excluded: set[str] = set()
    for dist in metadata.distributions(path=[str(site)]):
        if dist.metadata['Name'].lower() in EBTS_ONLY:
            excluded |= _top_level_names(dist)
    (prefix / SITE).mkdir(parents=True)
    for entry in site.iterdir():
        if entry.name not in excluded and entry.name != '__pycache__':
            (prefix / SITE / entry.name).symlink_to(entry)
    for tree in ('share', 'include'):
        if (venv / tree).is_dir():
            (prefix / tree).symlink_to(venv / tree)
    for entry in (venv / 'lib').iterdir():
        if not entry.name.startswith('python'):
            (prefix / 'lib' / entry.name).symlink_to(entry)
    (prefix / 'bin').mkdir()
    for name, text in (('ros2', ROS2), ('colcon', COLCON)):
        script = prefix / 'bin' / name
        script.write_text(text.format(python=base_python()))
        script.chmod(0o755)
    cmake = venv / 'bin' / 'cmake'
    if cmake.exists():
        (prefix / 'bin' / 'cmake').symlink_to(cmake)
    libs = ':'.join([str(prefix / 'lib'), *sorted(str(d) for d in (prefix / SITE).glob('ros_*.libs'))])
    setup = prefix / 'setup.bash'
    setup.write_text(SETUP.format(prefix=prefix, site=SITE, libs=libs))
    return setup


def link_ebts_only_packages(venv_from: Path, venv_to: Path) -> None:
    """Give a new venv the EBTS-only distributions of ``venv_from`` (what pip would install there)."""
    site_from, site_to = venv_from / SITE, venv_to / SITE
    for dist in metadata.distributions(path=[str(site_from)]):
        if dist.metadata['Name'].lower() in EBTS_ONLY:
            for name in _top_level_names(dist):
                if (site_from / name).exists() and not (site_to / name).exists():
                    (site_to / name).symlink_to(site_from / name)
