"""Planar two-link finger kinematics (numpy, vectorised over any leading axes).

Angles in radians. ``q1`` is the base joint angle measured from the finger's
mounting direction ``mount`` (so the first link points at ``mount + q1``),
``q2`` the elbow angle relative to the first link. Positions in px. The
simulator and a deployed fingertip agent turn a fingertip velocity into joint
velocities with the same :func:`limited_joint_step`.

Every number has the same bits on every host: sines and cosines come from
``portable_math``, and the 2 x 2 products and the solve are written out as
elementwise arithmetic (numpy's matrix product and ``linalg.solve`` go to
OpenBLAS, which picks its kernels by the CPU; a norm is a dispatched
reduction), each operation rounded once.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from ..portable_math import acos_scalar, atan2_scalar, cos, hypot, sin, sin_cos

Array = npt.NDArray[np.float64]
SHORTENINGS = 4  # rounds of shortening a step whose tip move is too long (each gets much closer)


def forward(base: Array, mount: Array | float, l1: float, l2: float, q: Array) -> tuple[Array, Array]:
    """(elbow, tip) positions (..., 2) for joint angles q (..., 2)."""
    a1 = mount + q[..., 0]
    a2 = a1 + q[..., 1]
    elbow = base + l1 * np.stack([cos(a1), sin(a1)], axis=-1)
    tip = elbow + l2 * np.stack([cos(a2), sin(a2)], axis=-1)
    return elbow, tip


def jacobian(mount: Array | float, l1: float, l2: float, q: Array) -> Array:
    """d(tip)/d(q), (..., 2, 2)."""
    a1 = mount + q[..., 0]
    a2 = a1 + q[..., 1]
    s1, c1, s2, c2 = sin(a1), cos(a1), sin(a2), cos(a2)
    return np.stack(
        [np.stack([-l1 * s1 - l2 * s2, -l2 * s2], axis=-1), np.stack([l1 * c1 + l2 * c2, l2 * c2], axis=-1)], axis=-2
    )


def _times(jac: Array, v: Array) -> Array:
    """J v (..., 2) of J (..., 2, 2) and v (..., 2)."""
    return np.stack([jac[..., 0, 0] * v[..., 0] + jac[..., 0, 1] * v[..., 1],
                     jac[..., 1, 0] * v[..., 0] + jac[..., 1, 1] * v[..., 1]], axis=-1)  # fmt: skip


def _transposed_times(jac: Array, v: Array) -> Array:
    """J^T v (..., 2) of J (..., 2, 2) and v (..., 2)."""
    return np.stack([jac[..., 0, 0] * v[..., 0] + jac[..., 1, 0] * v[..., 1],
                     jac[..., 0, 1] * v[..., 0] + jac[..., 1, 1] * v[..., 1]], axis=-1)  # fmt: skip


def damped_least_squares(jac: Array, velocity: Array, damping: float) -> Array:
    """Joint velocities q' = J^T (J J^T + lambda^2 I)^-1 v, (..., 2): well behaved near singularities."""
    a, b, c, d = jac[..., 0, 0], jac[..., 0, 1], jac[..., 1, 0], jac[..., 1, 1]
    lambda2 = damping * damping
    m00, m01, m11 = a * a + b * b + lambda2, a * c + b * d, c * c + d * d + lambda2  # J J^T + lambda^2 I
    det = m00 * m11 - m01 * m01  # > lambda^4: the matrix is positive definite
    v0, v1 = velocity[..., 0], velocity[..., 1]
    solved = np.stack([(m11 * v0 - m01 * v1) / det, (m00 * v1 - m01 * v0) / det], axis=-1)
    return _transposed_times(jac, solved)


def _length(v: Array) -> Array:
    length: Array = hypot(v[..., 0], v[..., 1])
    return length


def limited_joint_step(
    mount: Array | float,
    l1: float,
    l2: float,
    q: Array,
    tip_velocity: Array,
    damping: float,
    q_low: Array,
    q_high: Array,
) -> Array:
    """Joint change (..., 2) for one frame that moves the tips by ``tip_velocity`` [px/frame].

    Damped least squares gives the joint velocities; they are cut so that no
    joint passes its limit within the frame. Where one joint is cut, the
    other is solved again for what is left of the motion (alone it would
    swing the tip elsewhere, several times faster: near a stretched finger
    the two joints' moves mostly cancel). Last, a step that would still move
    the tip farther than asked is shortened (which keeps it within the
    limits, as both its ends are): a tip never moves faster than asked.
    """
    jac = jacobian(mount, l1, l2, q)
    qdot = damped_least_squares(jac, tip_velocity, damping)
    step = np.clip(q + qdot, q_low, q_high) - q
    cut = step != qdot
    one = cut[..., 0] != cut[..., 1]
    if np.any(one):
        rest = tip_velocity - _times(jac, np.where(cut, step, 0.0))
        lambda2 = damping * damping
        columns = np.stack(  # |J_j|^2 + lambda^2 per joint
            [jac[..., 0, 0] * jac[..., 0, 0] + jac[..., 1, 0] * jac[..., 1, 0] + lambda2,
             jac[..., 0, 1] * jac[..., 0, 1] + jac[..., 1, 1] * jac[..., 1, 1] + lambda2], axis=-1)  # fmt: skip
        alone = _transposed_times(jac, rest) / columns  # each joint's own DLS
        again = np.clip(q + np.where(cut, step, alone), q_low, q_high) - q
        step = np.where(one[..., None], again, step)
    wanted = _length(tip_velocity)
    origin = np.zeros(2)
    start = forward(origin, mount, l1, l2, q)[1]
    for _ in range(SHORTENINGS):  # the tip's move is nearly proportional to a step's length
        moved = _length(forward(origin, mount, l1, l2, q + step)[1] - start)
        too_far = moved > wanted * (1 + 1e-9)
        if not np.any(too_far):
            break
        step = step * np.where(too_far, wanted / np.maximum(moved, 1e-300), 1.0)[..., None]
    limited: Array = step
    return limited


def inverse(base: npt.ArrayLike, mount: float, l1: float, l2: float, tip: npt.ArrayLike, elbow_sign: float) -> Array:
    """Joint angles (q1, q2) putting the tip at ``tip``; ``elbow_sign`` picks the elbow side.

    Raises ValueError if the point is out of reach.
    """
    d = np.asarray(tip, dtype=float) - np.asarray(base, dtype=float)
    r2 = float(d[0] * d[0] + d[1] * d[1])
    c2 = (r2 - l1 * l1 - l2 * l2) / (2 * l1 * l2)
    if not -1.0 <= c2 <= 1.0:
        raise ValueError(
            f'tip {tuple(np.asarray(tip).tolist())} is out of reach of a finger at {tuple(np.asarray(base).tolist())}'
        )
    q2 = elbow_sign * acos_scalar(c2)
    sin_q2, cos_q2 = sin_cos(q2)
    q1 = atan2_scalar(float(d[1]), float(d[0])) - atan2_scalar(l2 * sin_q2, l1 + l2 * cos_q2) - mount
    q1 = (q1 + np.pi) % (2 * np.pi) - np.pi
    return np.array([q1, q2])
