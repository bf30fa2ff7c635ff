"""portable_math: fdlibm's formulas, within an ulp or two of libm, on arrays and in compiled code alike."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ebts_ga.core import portable_math as pm


def ulps(got: np.ndarray, want: np.ndarray) -> np.ndarray:
    return np.abs(got - want) / np.spacing(np.abs(want))


@pytest.mark.parametrize('scale', [0.7, 4.0, 300.0, 1e5, 1.5e6])
def test_sine_and_cosine_are_within_one_ulp_of_libm_over_the_reduced_range(scale):
    x = np.random.default_rng(int(scale)).uniform(-scale, scale, 100_000)
    for mine, libm in ((pm.sin, np.sin), (pm.cos, np.cos)):
        assert ulps(mine(x), libm(x)).max() <= 1.0
    s, c = zip(*(pm.sin_cos(float(v)) for v in x[:200]), strict=True)  # the compiled scalar form, the same bits
    assert np.array(s).tobytes() == pm.sin(x[:200]).tobytes() and np.array(c).tobytes() == pm.cos(x[:200]).tobytes()


def test_atan2_and_acos_are_within_an_ulp_or_two_of_libm_in_every_quadrant():
    rng = np.random.default_rng(7)
    y, x = rng.normal(size=(2, 100_000)) * rng.choice([1e-12, 1.0, 1e12], (2, 100_000))
    assert ulps(pm.atan2(y, x), np.arctan2(y, x)).max() <= 1.0
    assert [pm.atan2_scalar(float(a), float(b)) for a, b in zip(y[:100], x[:100], strict=True)] == list(
        pm.atan2(y[:100], x[:100])
    )
    c = rng.uniform(-1.0, 1.0, 100_000)
    assert ulps(pm.acos(c), np.arccos(c)).max() <= 2.0


def test_exact_values_and_signed_zeros_are_libm_s():
    assert pm.sin_cos(0.0) == (0.0, 1.0) and math.copysign(1.0, pm.sin(-0.0)) == -1.0
    assert pm.atan2(0.0, -1.0) == math.pi and pm.atan2(-0.0, -1.0) == -math.pi
    assert pm.atan2(1.0, 0.0) == math.pi / 2 and pm.atan2(-1.0, 0.0) == -math.pi / 2
    assert pm.atan2(1.0, 1.0) == math.pi / 4 and pm.acos(-1.0) == math.pi and pm.acos(1.0) == 0.0
    assert pm.hypot(3.0, 4.0) == 5.0
    units = pm.unit_vectors([0.0, math.pi / 2])
    assert units[0] == 1.0 and units[1].imag == 1.0 and abs(units[1].real) < 1e-16
