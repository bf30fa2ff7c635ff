"""Planar two-link finger kinematics (pure numpy, vectorised over any leading axes).

Angles in radians. ``q1`` is the base joint angle measured from the finger's
mounting direction ``mount`` (so the first link points at ``mount + q1``),
``q2`` the elbow angle relative to the first link. Positions in px. The
simulator and a deployed fingertip agent turn a fingertip velocity into joint
velocities with the same :func:`limited_joint_step`.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

Array = npt.NDArray[np.float64]
SHORTENINGS = 4  # rounds of shortening a step whose tip move is too long (each gets much closer)


def forward(base: Array, mount: Array | float, l1: float, l2: float, q: Array) -> tuple[Array, Array]:
    """(elbow, tip) positions (..., 2) for joint angles q (..., 2)."""
    a1 = mount + q[..., 0]
    a2 = a1 + q[..., 1]
    elbow = base + l1 * np.stack([np.cos(a1), np.sin(a1)], axis=-1)
    tip = elbow + l2 * np.stack([np.cos(a2), np.sin(a2)], axis=-1)
    return elbow, tip


def jacobian(mount: Array | float, l1: float, l2: float, q: Array) -> Array:
    """d(tip)/d(q), (..., 2, 2)."""
    a1 = mount + q[..., 0]
    a2 = a1 + q[..., 1]
    s1, c1, s2, c2 = np.sin(a1), np.cos(a1), np.sin(a2), np.cos(a2)
    return np.stack(
        [np.stack([-l1 * s1 - l2 * s2, -l2 * s2], axis=-1), np.stack([l1 * c1 + l2 * c2, l2 * c2], axis=-1)], axis=-2
    )


def damped_least_squares(jac: Array, velocity: Array, damping: float) -> Array:
    """Joint velocities q' = J^T (J J^T + lambda^2 I)^-1 v, (..., 2): well behaved near singularities."""
    jjt = jac @ np.swapaxes(jac, -1, -2)
    jjt = jjt + (damping**2) * np.eye(2)
    solved = np.linalg.solve(jjt, velocity[..., None])[..., 0]
    step: Array = (np.swapaxes(jac, -1, -2) @ solved[..., None])[..., 0]
    return step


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
        rest = tip_velocity - (jac @ np.where(cut, step, 0.0)[..., None])[..., 0]
        columns = np.sum(jac * jac, axis=-2) + damping**2  # |J_j|^2 + lambda^2 per joint
        alone = (np.swapaxes(jac, -1, -2) @ rest[..., None])[..., 0] / columns  # each joint's own DLS
        again = np.clip(q + np.where(cut, step, alone), q_low, q_high) - q
        step = np.where(one[..., None], again, step)
    wanted = np.linalg.norm(tip_velocity, axis=-1)
    origin = np.zeros(2)
    start = forward(origin, mount, l1, l2, q)[1]
    for _ in range(SHORTENINGS):  # the tip's move is nearly proportional to a step's length
        moved = np.linalg.norm(forward(origin, mount, l1, l2, q + step)[1] - start, axis=-1)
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
    r2 = float(d @ d)
    c2 = (r2 - l1 * l1 - l2 * l2) / (2 * l1 * l2)
    if not -1.0 <= c2 <= 1.0:
        raise ValueError(
            f'tip {tuple(np.asarray(tip).tolist())} is out of reach of a finger at {tuple(np.asarray(base).tolist())}'
        )
    q2 = elbow_sign * np.arccos(c2)
    q1 = np.arctan2(d[1], d[0]) - np.arctan2(l2 * np.sin(q2), l1 + l2 * np.cos(q2)) - mount
    q1 = (q1 + np.pi) % (2 * np.pi) - np.pi
    return np.array([q1, q2])
