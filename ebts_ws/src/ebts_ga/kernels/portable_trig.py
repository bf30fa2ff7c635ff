"""portable_math's sin and cos over arrays: the source of the compiled module ``ebts_ga.core._portable_trig``.

setup.py has numba compile the kernels of ``EXPORTS`` ahead of time
(:mod:`ebts_ga.kernel_build`); each element gets the bits of
``portable_math.sin_cos``, which numba compiles without fast-math.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ebts_ga.core.portable_math import sin_cos

EXPORTS = {'sin': 'f8[::1](f8[::1])', 'cos': 'f8[::1](f8[::1])'}

_sin_cos = njit(nogil=True)(sin_cos)


@njit(nogil=True)
def sin(x: np.ndarray) -> np.ndarray:
    """The sine of each element of x [rad]."""
    out = np.empty(x.shape[0])
    for i in range(x.shape[0]):
        out[i] = _sin_cos(x[i])[0]
    return out


@njit(nogil=True)
def cos(x: np.ndarray) -> np.ndarray:
    """The cosine of each element of x [rad]."""
    out = np.empty(x.shape[0])
    for i in range(x.shape[0]):
        out[i] = _sin_cos(x[i])[1]
    return out
