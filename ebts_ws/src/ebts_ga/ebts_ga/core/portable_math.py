"""Trigonometry with one fixed formula: the same bits on every x86-64 host, whatever its SIMD level.

Why: ``math.sin`` and ``np.sin`` are not one function. glibc picks its
libm code by the CPU's features at load time (an FMA build on hosts with
FMA and AVX2), numpy dispatches its own SIMD loops by CPU (AVX-512 hosts get
other sin, cos and exp), and either may round the last bit differently. A
fitness that passes through them depends on the host; a seed would no
longer fix a run. These functions are fdlibm's (FreeBSD msun ``k_sin.c``,
``k_cos.c``, ``s_atan.c``, ``e_atan2.c``, the arithmetic unchanged, the
special cases of infinities left out) written in plain float64 arithmetic:
every operation is an IEEE-754 add, multiply, divide or square root,
rounded once, so they give the same bits wherever they run, in Python or
compiled by numba without fast-math, which fuses and reorders nothing
(``tests/ebts_ga/core/test_portable_math.py`` checks them against libm to
within an ulp or two, and the suite checks whole evaluations under every
CPU dispatch this host has).

The scalar functions ``sin_cos``, ``atan2_scalar``, ``acos_scalar`` and
``hypot_scalar`` are plain Python, for set-up; kernels compile ``sin_cos``
and ``hypot_scalar`` (``njit(sin_cos)``: the same bits); ``sin`` and ``cos`` work over arrays,
compiled by numba ahead of time (``_portable_trig``, from ``kernels/portable_trig.py``
beside setup.py: no process imports numba at run time); ``hypot`` and ``unit_vectors`` work on arrays
with numpy's elementwise arithmetic. Arguments of sin and cos are reduced by
pi/2 in three parts; they are within 1 ulp of libm for ``|x| < 1.6e6``
rad (atan2 and acos within 2)
(beyond that, still the same bits everywhere, less accurate).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import numpy.typing as npt

# pi/2 in three parts, each of the first two with 33 significant bits, so n * part is exact for |n| < 2^20
_INV_PIO2 = 6.36619772367581382433e-01
_PIO2_1 = 1.57079632673412561417e00
_PIO2_2 = 6.07710050630396597660e-11
_PIO2_2T = 2.02226624879595063154e-21
# sin and cos on [-pi/4, pi/4]
_S1, _S2, _S3 = -1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04
_S4, _S5, _S6 = 2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10
_C1, _C2, _C3 = 4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05
_C4, _C5, _C6 = -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11
# atan: its value at 0.5, 1, 1.5 and inf, each in a high and a low part, and the polynomial
_ATAN_HI = (
    4.63647609000806093515e-01,
    7.85398163397448278999e-01,
    9.82793723247329054082e-01,
    1.57079632679489655800e00,
)
_ATAN_LO = (
    2.26987774529616870924e-17,
    3.06161699786838301793e-17,
    1.39033110312309984516e-17,
    6.12323399573676603587e-17,
)
_AT0, _AT1, _AT2 = 3.33333333333329318027e-01, -1.99999999998764832476e-01, 1.42857142725034663711e-01
_AT3, _AT4, _AT5 = -1.11111104054623557880e-01, 9.09088713343650656196e-02, -7.69187620504482999495e-02
_AT6, _AT7, _AT8 = 6.66107313738753120669e-02, -5.83357013379057348645e-02, 4.97687799461593236017e-02
_AT9, _AT10 = -3.65315727442169155270e-02, 1.62858201153657823623e-02
_PI = 3.1415926535897931160e00
_PI_LO = 1.2246467991473531772e-16
_PIO2 = 1.5707963267948965580e00


def sin_cos(x: float) -> tuple[float, float]:
    """(sin x, cos x) of a finite x [rad], by fdlibm's reduction and kernels."""
    n = math.floor(x * _INV_PIO2 + 0.5)
    t = x - n * _PIO2_1  # exact
    w = n * _PIO2_2
    r = t - w
    w = n * _PIO2_2T - ((t - r) - w)
    y0 = r - w  # x - n pi/2, in two parts
    y1 = (r - y0) - w
    z = y0 * y0
    v = z * y0
    p = _S2 + z * (_S3 + z * (_S4 + z * (_S5 + z * _S6)))
    s = y0 - ((z * (0.5 * y1 - v * p) - y1) - v * _S1)
    q = z * (_C1 + z * (_C2 + z * (_C3 + z * (_C4 + z * (_C5 + z * _C6)))))
    hz = 0.5 * z
    one_less = 1.0 - hz
    c = one_less + (((1.0 - one_less) - hz) + (z * q - y0 * y1))
    quadrant = int(n) & 3
    if quadrant == 0:
        return s, c
    if quadrant == 1:
        return c, -s
    if quadrant == 2:
        return -s, -c
    return -c, s


def _atan(x: float) -> float:
    """The arc tangent of a finite x, by fdlibm's argument reduction and polynomial."""
    ax = abs(x)
    if ax >= 7.378697629483821e19:  # 2^66: atan is pi/2 to the last bit
        part = _ATAN_HI[3] + _ATAN_LO[3]
        return part if x > 0.0 else -part
    which = -1
    if ax >= 0.4375:
        if ax < 1.1875:
            if ax < 0.6875:
                which, ax = 0, (2.0 * ax - 1.0) / (2.0 + ax)
            else:
                which, ax = 1, (ax - 1.0) / (ax + 1.0)
        elif ax < 2.4375:
            which, ax = 2, (ax - 1.5) / (1.0 + 1.5 * ax)
        else:
            which, ax = 3, -1.0 / ax
    elif ax < 7.450580596923828e-09:  # 2^-27: atan x is x
        return x
    z = ax * ax
    w = z * z
    s1 = z * (_AT0 + w * (_AT2 + w * (_AT4 + w * (_AT6 + w * (_AT8 + w * _AT10)))))
    s2 = w * (_AT1 + w * (_AT3 + w * (_AT5 + w * (_AT7 + w * _AT9))))
    if which < 0:
        result = ax - ax * (s1 + s2)
    else:
        result = _ATAN_HI[which] - ((ax * (s1 + s2) - _ATAN_LO[which]) - ax)
    return result if x >= 0.0 else -result


def atan2_scalar(y: float, x: float) -> float:
    """The angle of (x, y) in [-pi, pi] of finite x and y, by fdlibm's atan2 (``atan2(0, 0)`` is 0)."""
    if x == 1.0:
        return _atan(y)
    if y == 0.0:
        if x > 0.0 or (x == 0.0 and math.copysign(1.0, x) > 0.0):
            return y
        return math.copysign(_PI, y)
    if x == 0.0:
        return math.copysign(_PIO2, y)
    ratio = abs(y / x)
    if ratio > 1.152921504606847e18:  # 2^60: the angle is pi/2 to the last bit
        z = _PIO2 + 0.5 * _PI_LO
    elif x < 0.0 and ratio < 8.673617379884035e-19:  # 2^-60
        z = 0.0
    else:
        z = _atan(ratio)
    if x > 0.0:
        return z if y > 0.0 else -z
    if y > 0.0:
        return _PI - (z - _PI_LO)
    return (z - _PI_LO) - _PI


def hypot_scalar(x: float, y: float) -> float:
    """sqrt(x x + y y), rounded at each step (libm's hypot is dispatched like sin; no overflow here)."""
    return math.sqrt(x * x + y * y)


def acos_scalar(x: float) -> float:
    """The arc cosine in [0, pi] of x in [-1, 1], as the angle of (x, sqrt(1 - x^2))."""
    return atan2_scalar(math.sqrt((1.0 - x) * (1.0 + x)), x)


def sin(x: npt.ArrayLike) -> Any:
    """The sine of x [rad], elementwise (compiled: the bits of ``sin_cos``), in float64, shaped as x."""
    from . import _portable_trig  # compiled at build time, after this module (setup.py reads it)

    return _elementwise(_portable_trig.sin, x)


def cos(x: npt.ArrayLike) -> Any:
    """The cosine of x [rad], elementwise (compiled: the bits of ``sin_cos``), in float64, shaped as x."""
    from . import _portable_trig

    return _elementwise(_portable_trig.cos, x)


def _elementwise(kernel: Callable[[npt.NDArray[np.float64], npt.NDArray[np.float64]], None], x: npt.ArrayLike) -> Any:
    """``kernel`` (1-D, contiguous, into its second argument) on every element of x, shaped as x (as a ufunc)."""
    a = np.asarray(x, dtype=np.float64)  # (not ascontiguousarray: it makes a scalar 1-D)
    out = np.empty(a.shape)
    kernel(np.ascontiguousarray(a.reshape(-1)), out.reshape(-1))
    return out[()]


def hypot(x: npt.ArrayLike, y: npt.ArrayLike) -> Any:
    """sqrt(x x + y y), elementwise: the bits of ``hypot_scalar``."""
    x, y = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
    return np.sqrt(x * x + y * y)


def unit_vectors(angles: npt.ArrayLike) -> npt.NDArray[np.complex128]:
    """The unit vector cos a + i sin a of each angle a [rad] (numpy's complex exp goes through libm).

    For the few angles of a task's set-up: computed in Python, without numba.
    """
    a = np.asarray(angles, dtype=np.float64)
    units = np.empty(a.shape, dtype=np.complex128)
    for index, angle in np.ndenumerate(a):
        s, c = sin_cos(float(angle))
        units[index] = complex(c, s)
    return units
