"""package.xml declares what each package imports, to run and to build, and nothing else; the licence file exists."""

from __future__ import annotations

import re
import sys
import xml.etree.ElementTree as ET

import pytest

from conftest import REPO, WORKSPACE
from support.imports import imported_modules, imports_of

# imported top-level module -> the dependency that provides it (rosdep key, or 'pip:<name>')
PROVIDERS = {
    'numpy': 'python3-numpy',
    'sympy': 'python3-sympy',
    'scipy': 'python3-scipy',
    'yaml': 'python3-yaml',
    'matplotlib': 'python3-matplotlib',
    'tqdm': 'python3-tqdm',
    'PIL': 'python3-pil',
    'numba': 'python3-numba',
    'setuptools': 'python3-setuptools',
    'llvmlite': 'python3-llvmlite',
    'pybullet': 'pip:pybullet',
    'mcap': 'pip:mcap',
    'rosbags': 'pip:rosbags',
    'zstandard': 'python3-zstandard',
    'lz4': 'python3-lz4',
    'rclpy': 'rclpy',
    'ebts_msgs': 'ebts_msgs',
    'ebts_ga': 'ebts_ga',
    'builtin_interfaces': 'builtin_interfaces',
    **{
        m: m
        for m in (
            'std_msgs',
            'sensor_msgs',
            'geometry_msgs',
            'nav_msgs',
            'rosgraph_msgs',
            'std_srvs',
            'visualization_msgs',
            'lifecycle_msgs',
        )
    },
    'rcl_interfaces': 'rcl_interfaces',
    'ament_index_python': 'ament_index_python',
}
# imported by the packages' setup.py only (the kernels' ahead-of-time build, the console scripts), never at run time
BUILD_HELPERS = {'ebts_ga/kernel_build.py', 'ebts_ga/script_build.py'}


def declared(package: str, tags: tuple[str, ...] = ('depend', 'exec_depend')) -> set[str]:
    text = (WORKSPACE / 'src' / package / 'package.xml').read_text()
    root = ET.fromstring(text)
    keys = {e.text for tag in tags for e in root.iter(tag)}
    if 'exec_depend' in tags:  # pip-only dependencies are named in a comment of the run-time block
        runtime = text.split('<test_depend>')[0]
        keys |= {
            f'pip:{name.strip()}'
            for comment in re.findall(r'<!--\s*pip only[^:]*:([^>]*)-->', runtime)
            for name in re.sub(r'\([^)]*\)', '', comment).split(',')
        }
    return {k for k in keys if k}


def providers(package: str, modules: set[str]) -> set[str]:
    names = {n.split('.')[0] for n in modules} - set(sys.stdlib_module_names) - {package, '__future__'}
    unknown = names - set(PROVIDERS)
    assert not unknown, f'{package} imports {sorted(unknown)}: add them to PROVIDERS and package.xml'
    return {PROVIDERS[n] for n in names}


def needed(package: str) -> set[str]:
    files = imported_modules(WORKSPACE / 'src' / package / package)
    return providers(package, {n for f, names in files.items() if f not in BUILD_HELPERS for n in names})


def needed_to_build(package: str) -> set[str]:
    """What setup.py, the kernel sources beside it (kernels/) and the build helpers of the package import."""
    source = WORKSPACE / 'src' / package
    files = [source / 'setup.py', *sorted((source / 'kernels').glob('*.py'))]
    modules = {n for path in files for n in imports_of(path, path.relative_to(source))}
    modules |= {n for f, names in imported_modules(source / package).items() if f in BUILD_HELPERS for n in names}
    return providers(package, modules)


@pytest.mark.parametrize('package', ['ebts_ga', 'ebts_sim'])
def test_run_dependencies_are_exactly_the_imports(package):
    assert declared(package) == needed(package)


@pytest.mark.parametrize('package', ['ebts_ga', 'ebts_sim'])
def test_build_dependencies_are_exactly_the_imports_of_the_build(package):
    assert declared(package, ('depend', 'build_depend')) == needed_to_build(package)


def test_ebts_sim_depends_on_ebts_ga_and_not_the_reverse():
    assert 'ebts_ga' in declared('ebts_sim') and 'ebts_sim' not in declared('ebts_ga')


def test_every_package_names_the_licence_of_the_license_file():
    assert 'Apache License' in (REPO / 'LICENSE').read_text() and 'Version 2.0' in (REPO / 'LICENSE').read_text()
    for package in ('ebts_msgs', 'ebts_ga', 'ebts_sim'):
        root = ET.fromstring((WORKSPACE / 'src' / package / 'package.xml').read_text())
        assert [e.text for e in root.iter('license')] == ['Apache-2.0']
