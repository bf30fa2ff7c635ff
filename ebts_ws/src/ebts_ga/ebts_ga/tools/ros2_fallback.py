"""A minimal `ros2` command for workspaces whose ROS 2 comes from pip wheels.

The package index carries no ros2cli, so EBTS installs this stand-in (see the
environment hook of ebts_ga). It mirrors ros2cli where it is implemented:

* ``ros2 run [--prefix CMD] PKG EXE [args...]`` resolves ``EXE`` as ros2run
  does (the package's prefix from the ament index, then an executable file
  named ``EXE`` anywhere under ``<prefix>/lib/<PKG>``), and answers an unknown
  package or executable with ros2run's messages and exit status 1. Arguments,
  ``--ros-args ...`` included, pass through untouched. The executable replaces
  this process (exec), so its PID is the one the caller started.
* ``ros2 pkg list``, ``ros2 pkg prefix PKG``, ``ros2 pkg executables [PKG]``.
* ``ros2 bag info|play|convert|reindex ...`` run EBTS's bag tool
  (``ros2 run ebts_ga bag VERB ...``), whose flags are the subset of
  ros2bag's that it implements.
* ``ros2 topic``, ``node``, ``param``, ``service`` and ``lifecycle``: the
  subset of ros2cli's verbs in :mod:`ebts_ga.tools.ros2_graph`, to observe and
  control running nodes.

Where a real ROS 2 install provides ``ros2``, the hook does not put this one
on PATH.
"""

from __future__ import annotations

import argparse
import os
import shlex
import sys
from collections.abc import Sequence

from ament_index_python.packages import PackageNotFoundError, get_package_prefix, get_packages_with_prefixes

from ..child_processes import executable_paths, matching_executables
from ..cli import HelpFormatter
from .ros2_graph import add_verbs


def _run(args: argparse.Namespace) -> int | str:
    try:
        matches = matching_executables(args.package_name, args.executable_name)
    except PackageNotFoundError:
        return f"Package '{args.package_name}' not found"
    if not matches:
        return 'No executable found'
    if len(matches) > 1:
        return 'Multiple executables found:' + ''.join(f'\n- {p}' for p in matches)
    command = shlex.split(args.prefix) if args.prefix else []
    command += [matches[0], *args.argv]
    sys.stdout.flush()
    sys.stderr.flush()
    try:
        os.execvp(command[0], command)
    except OSError as exc:
        return f'Failed to execute {command[0]}: {exc}'
    return 0  # not reached: exec replaced the process


def _pkg(args: argparse.Namespace) -> int | str:
    if args.pkg_verb == 'list':
        for name in sorted(get_packages_with_prefixes()):
            print(name)
        return 0
    try:
        if args.pkg_verb == 'prefix':
            print(get_package_prefix(args.package_name))
            return 0
        names = [args.package_name] if args.package_name else sorted(get_packages_with_prefixes())
        for name in names:
            for path in executable_paths(name):
                print(name, os.path.basename(path))
    except PackageNotFoundError:
        return f"Package not found: {args.package_name}"
    return 0


def _bag(args: argparse.Namespace) -> int | str:
    try:
        matches = matching_executables('ebts_ga', 'bag')
    except PackageNotFoundError:
        return "Package 'ebts_ga' not found"
    if not matches:
        return 'No executable found'
    sys.stdout.flush()
    os.execv(matches[0], [matches[0], args.bag_verb, *args.argv])
    return 0  # not reached


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the fallback command (subset of ros2cli)."""
    parser = argparse.ArgumentParser(
        formatter_class=HelpFormatter,
        prog='ros2',
        description='EBTS fallback ros2 command: run, pkg, bag info, play, convert and reindex, and a subset of '
        'topic, node, param, service and lifecycle.',
    )
    verbs = parser.add_subparsers(dest='verb', metavar='VERB')
    run = verbs.add_parser('run', formatter_class=HelpFormatter, help='Run a package specific executable')
    run.add_argument(
        '--prefix', metavar='PREFIX', help='Prefix command, which should go before the executable (default: none)'
    )
    run.add_argument('package_name', help='Name of the ROS package')
    run.add_argument('executable_name', help='Name of the executable')
    run.add_argument('argv', nargs=argparse.REMAINDER, help='Pass arbitrary arguments to the executable')
    run.set_defaults(func=_run)
    pkg = verbs.add_parser('pkg', formatter_class=HelpFormatter, help='Various package related sub-commands')
    pkg_verbs = pkg.add_subparsers(dest='pkg_verb', metavar='PKG_VERB', required=True)
    pkg_verbs.add_parser('list', formatter_class=HelpFormatter, help='Output a list of available packages')
    prefix = pkg_verbs.add_parser('prefix', formatter_class=HelpFormatter, help='Output the prefix path of a package')
    prefix.add_argument('package_name')
    exes = pkg_verbs.add_parser(
        'executables', formatter_class=HelpFormatter, help='Output a list of package specific executables'
    )
    exes.add_argument('package_name', nargs='?')
    pkg.set_defaults(func=_pkg)
    bag = verbs.add_parser(
        'bag',
        formatter_class=HelpFormatter,
        help='Various rosbag related sub-commands (info, play, convert and reindex, by EBTS)',
    )
    bag.add_argument('bag_verb', choices=['info', 'play', 'convert', 'reindex'])
    bag.add_argument('argv', nargs=argparse.REMAINDER, help='the verb\'s arguments')
    bag.set_defaults(func=_bag)
    add_verbs(verbs, HelpFormatter)
    return parser


def main(argv: Sequence[str] | None = None) -> int | str:
    """Entry point; returns an exit status, or a message for stderr with status 1."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, 'func', None):
        parser.print_help()
        return 0
    try:
        return args.func(args)
    except KeyboardInterrupt:  # Ctrl-C while a command waits: stop, without a traceback
        return 130


if __name__ == '__main__':
    sys.exit(main())
