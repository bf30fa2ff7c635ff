"""portable_math's sin and cos over arrays: the source of the compiled module ``ebts_ga.core._portable_trig``.

setup.py has numba compile the kernels of ``EXPORTS`` ahead of time
(:mod:`ebts_ga.kernel_build`); each element gets the bits of
``portable_math.sin_cos``, which numba compiles without fast-math.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ebts_ga.core.portable_math import sin_cos

EXPORTS = {'sin': 'void(f8[::1], f8[::1])', 'cos': 'void(f8[::1], f8[::1])'}
ALLOCATES = False  # each kernel writes into the array it is given

_sin_cos = njit(nogil=True)(sin_cos)


@njit(nogil=True)
def sin(x: np.ndarray, out: np.ndarray) -> None:
    """The sine of each element of x [rad], into ``out`` (as long as x)."""
    for i in range(x.shape[0]):
        out[i] = _sin_cos(x[i])[0]


@njit(nogil=True)
def cos(x: np.ndarray, out: np.ndarray) -> None:
    """The cosine of each element of x [rad], into ``out`` (as long as x)."""
    for i in range(x.shape[0]):
        out[i] = _sin_cos(x[i])[1]
