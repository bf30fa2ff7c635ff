"""The same bits on every x86-64 host: whatever CPU code numpy, OpenBLAS, glibc's libm and numba pick.

Each variant below makes one library take the code a CPU with fewer
features would get; the evaluations of both tasks (tests/support/evaluation_bits.py,
in a subprocess each) must give the same bytes under all of them.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import numpy as np
import pytest

from conftest import run_cmd
from ebts_sim.portable_libm import portable_environment

SCRIPT = Path(__file__).resolve().parents[1] / 'support' / 'evaluation_bits.py'


def dispatched_levels() -> list[str]:
    """numpy's dispatch targets above its baseline that this host has (each one switched off in turn)."""
    from numpy._core._multiarray_umath import __cpu_dispatch__, __cpu_features__

    return [name for name in __cpu_dispatch__ if __cpu_features__.get(name)]


def bits(env_changes: dict[str, str], tmp_path: Path) -> list[str]:
    env = portable_environment(os.environ) | env_changes
    done = run_cmd([sys.executable, str(SCRIPT)], env=env, timeout=240, cwd=tmp_path)
    assert done.returncode == 0, done.stderr[-3000:]
    return done.stdout.splitlines()


@pytest.fixture(scope='module')
def reference(tmp_path_factory) -> list[str]:
    """The bits as this host computes them by default."""
    found = bits({}, tmp_path_factory.mktemp('reference'))
    assert [line.split()[:2] for line in found] == [[t, str(k)] for t in ('collective', 'hand') for k in (1, 2, 4)]
    return found


def test_this_host_has_a_numpy_dispatch_level_to_switch_off():
    # the test below is only as strong as the levels it can switch off here
    assert dispatched_levels(), f'numpy {np.__version__} dispatches to no level above its baseline on this host'


@pytest.mark.parametrize(
    'name, changes',
    [
        *[(f'numpy without {level}', {'NPY_DISABLE_CPU_FEATURES': level}) for level in dispatched_levels()],
        ('OpenBLAS as on a Prescott', {'OPENBLAS_CORETYPE': 'Prescott'}),
        ('glibc without AVX and AVX2 either', {'GLIBC_TUNABLES': 'glibc.cpu.hwcaps=-FMA,-FMA4,-AVX2,-AVX'}),
        ('numba for a generic x86-64', {'NUMBA_CPU_NAME': 'generic'}),
    ],
)
def test_evaluations_have_the_same_bits_whatever_code_the_cpu_gets(name, changes, reference, tmp_path):
    if 'NUMBA_CPU_NAME' in changes:  # its own cache: compiled code for the host must not be reused
        changes = changes | {'NUMBA_CACHE_DIR': str(tmp_path / 'numba-cache')}
    assert bits(changes, tmp_path) == reference, name
