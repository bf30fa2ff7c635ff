"""portable_math: fdlibm's formulas, within an ulp or two of libm, the same bits in Python and compiled."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
from numba import njit

from ebts_ga.core import portable_math as pm


def ulps(got: np.ndarray, want: np.ndarray) -> np.ndarray:
    return np.abs(got - want) / np.spacing(np.abs(want))


@pytest.mark.parametrize('scale', [0.7, 4.0, 300.0, 1e5, 1.5e6])
def test_sine_and_cosine_are_within_one_ulp_of_libm_and_the_same_bits_in_python_and_compiled(scale):
    x = np.random.default_rng(int(scale)).uniform(-scale, scale, 100_000)
    for mine, libm in ((pm.sin, np.sin), (pm.cos, np.cos)):
        assert ulps(mine(x), libm(x)).max() <= 1.0
    python = np.array([pm.sin_cos(float(v)) for v in x[:2000]])
    compiled = njit(pm.sin_cos)
    assert python.tobytes() == np.array([compiled(float(v)) for v in x[:2000]]).tobytes()
    assert python[:, 0].tobytes() == pm.sin(x[:2000]).tobytes() and python[:, 1].tobytes() == pm.cos(x[:2000]).tobytes()


def test_sine_and_cosine_keep_their_arguments_shape_as_a_ufunc_would():
    x = np.linspace(-3.0, 3.0, 12).reshape(3, 4)
    for mine in (pm.sin, pm.cos):
        whole = mine(x)
        assert whole.shape == (3, 4) and mine(x.T).tobytes() == whole.T.copy().tobytes()
        assert mine(x[:, ::2]).tobytes() == whole[:, ::2].copy().tobytes()  # a strided view
        assert np.shape(mine(x[1, 2])) == () and mine(x[1, 2]) == whole[1, 2]  # a scalar gives a scalar
        assert np.shape(mine(0.5)) == () and mine([0.5, 1]).shape == (2,)


def test_atan2_and_acos_are_within_an_ulp_or_two_of_libm_in_every_quadrant():
    rng = np.random.default_rng(7)
    y, x = rng.normal(size=(2, 20_000)) * rng.choice([1e-12, 1.0, 1e12], (2, 20_000))
    angles = np.array([pm.atan2_scalar(float(a), float(b)) for a, b in zip(y, x, strict=True)])
    assert ulps(angles, np.arctan2(y, x)).max() <= 2.0
    c = rng.uniform(-1.0, 1.0, 20_000)
    assert ulps(np.array([pm.acos_scalar(float(v)) for v in c]), np.arccos(c)).max() <= 2.0


def test_exact_values_and_signed_zeros_are_libm_s():
    assert pm.sin_cos(0.0) == (0.0, 1.0) and math.copysign(1.0, pm.sin_cos(-0.0)[0]) == -1.0
    assert pm.atan2_scalar(0.0, -1.0) == math.pi and pm.atan2_scalar(-0.0, -1.0) == -math.pi
    assert pm.atan2_scalar(1.0, 0.0) == math.pi / 2 and pm.atan2_scalar(-1.0, 0.0) == -math.pi / 2
    assert pm.atan2_scalar(1.0, 1.0) == math.pi / 4 and pm.acos_scalar(-1.0) == math.pi and pm.acos_scalar(1.0) == 0
    assert pm.hypot(3.0, 4.0) == 5.0 == pm.hypot_scalar(3.0, 4.0)
    units = pm.unit_vectors([0.0, math.pi / 2])
    assert units[0] == 1.0 and units[1].imag == 1.0 and abs(units[1].real) < 1e-16


def test_a_process_that_only_sets_up_tasks_never_imports_numba():
    # the coordinator, the bag tools and a collective agent import the core: numba would cost each ~0.8 s
    code = (
        'import sys; from ebts_ga.core import get_task; '
        "[get_task(t).checked_params(4, {}) for t in ('collective', 'hand')]; print('numba' in sys.modules)"
    )
    done = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, timeout=60)
    assert done.stdout.strip() == 'False', done.stderr
