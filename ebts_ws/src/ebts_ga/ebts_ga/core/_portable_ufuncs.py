"""portable_math's sin and cos as numpy ufuncs, compiled by numba (imported on first use only)."""

from __future__ import annotations

from numba import njit, vectorize

from .portable_math import sin_cos

_sin_cos = njit(cache=True, nogil=True)(sin_cos)


@vectorize(['float64(float64)'], cache=True)  # type: ignore[untyped-decorator, no-untyped-call]
def sin(x: float) -> float:
    """The sine of x [rad], elementwise."""
    return _sin_cos(x)[0]


@vectorize(['float64(float64)'], cache=True)  # type: ignore[untyped-decorator, no-untyped-call]
def cos(x: float) -> float:
    """The cosine of x [rad], elementwise."""
    return _sin_cos(x)[1]
