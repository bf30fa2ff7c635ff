"""The same bits on every x86-64 host: whatever CPU code numpy, OpenBLAS and glibc's libm pick.

Each variant below makes one library take the code a CPU with fewer
features would get; the evaluations of both tasks (tests/support/evaluation_bits.py,
in a subprocess each) must give the same bytes under all of them. The compiled
kernels (numba, ahead of time, at build) hold baseline x86-64 code only, the
same on every host, and their fused multiply-adds call libm's fma, which the
glibc variant sends to its code for CPUs without FMA.
"""

from __future__ import annotations

import os
import platform
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import ebts_ga.core._portable_trig
import ebts_sim.collective.frame_numerics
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
    assert [line.split()[:2] for line in found[:-1]] == [[t, str(k)] for t in ('collective', 'hand') for k in (1, 2, 4)]
    assert found[-1] == 'numba imported: False', found[-1]  # the kernels were compiled at build: no numba at run time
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
    ],
)
def test_evaluations_have_the_same_bits_whatever_code_the_cpu_gets(name, changes, reference, tmp_path):
    assert bits(changes, tmp_path) == reference, name


@pytest.mark.skipif(platform.machine() != 'x86_64', reason='reads x86-64 instructions')
@pytest.mark.parametrize('kernels', [ebts_sim.collective.frame_numerics, ebts_ga.core._portable_trig])
def test_the_compiled_kernels_hold_baseline_x86_64_code_only(kernels):
    # the same machine code on every host: no AVX (VEX- or EVEX-coded 'v...' instructions, ymm or zmm registers)
    assert kernels.__file__.endswith('.so'), kernels.__file__
    objdump = shutil.which('objdump')
    assert objdump, 'objdump (binutils) is needed to read the kernels'
    listing = subprocess.run([objdump, '-d', '--no-show-raw-insn', kernels.__file__], capture_output=True, text=True)
    instructions = [line.split('\t')[1].split() for line in listing.stdout.splitlines() if '\t' in line]
    mnemonics = [words[0] for words in instructions if words]
    assert len(mnemonics) > 1000 and 'mulsd' in mnemonics, listing.stdout[:2000]
    beyond = sorted({m for m in mnemonics if m.startswith('v')} | set(re.findall(r'%[yz]mm\d+', listing.stdout)))
    assert beyond == [], beyond
