"""The multi-fingered hand task: planar two-link fingers transfer an object to the central goal.

Table (n = 6, m = 4, G = 256): three tactile elements (at +45, 0 and -45 deg
about the fingertip's outward direction), each a 2-bit grade of its normal
force; A1 move/stop and A2..A4 one of 8 directions, 000 first and then
counter-clockwise in 45 deg steps (our reading of the paper's lost Table 2).

Which frame the directions are in is the reading ``direction_frame``:

* ``finger`` (the default): each fingertip reads them in its own finger's
  frame, 000 along the finger's mounting direction (the direction its base
  joint's zero points, towards the middle of the hand). Every finger is the
  first one turned about the goal, and all share one table, so this is the
  reading under which the shared table means the same movement to every
  finger -- as a robot's wheels move it relative to its own body in the
  collective task, whose agent model the paper calls "similar" to the
  fingertip's ("Although this agent model is similar to that of the
  collective task, this object transfer task is accomplished only by contact
  force"). The mounting direction, not the direction from base to tip: it
  is fixed (the frame of the finger's base, in which its joint angles are
  measured), so a row means one movement wherever the finger is, as a wheel
  command does; the base-to-tip direction turns as the finger moves.
* ``world``: 000 = +x for every fingertip, the model before readings. Out
  of contact every fingertip reads row 0 and so moves in one world
  direction: two opposed fingertips cannot close on the object from two
  sides, while the paper's hands "grasped the object and transferred it".

Every number is a named parameter of :class:`HandParams`. Units: px (the
800 x 800 px field of the paper, origin at its centre), frames, degrees.
"paper" marks values from the source text; "ours" the ones it lost or never
gave (docs/design.md, section 2). Layout (ours, after Fig. 9): each finger is a
planar 2-link arm on a fixed base; hand 1 has its fingers' bases left and
right of the goal, hand 2 below and above it, and the fingertips start in the
four quadrants, towards the corners. Only the fingertips touch the object
(the links have no collision shape). The physics lives in ebts_sim.hand;
what a fingertip agent needs without it (grading forces, turning a chosen
direction into joint velocities within the limits) is here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
import numpy.typing as npt

from ..portable_math import sin_cos, unit_vectors
from ..spec import BitField, BitLayout, TableSpec
from .finger_kinematics import inverse, limited_joint_step
from .params import TaskParams
from .scoring import ScoringParams

FORCE_GRADES = ('none', 'light', 'medium', 'strong')
DIRECTIONS = ('E', 'NE', 'N', 'NW', 'W', 'SW', 'S', 'SE')

HAND = TableSpec(
    'hand',
    BitLayout.of(
        BitField('touch_left', 2, FORCE_GRADES),
        BitField('touch_center', 2, FORCE_GRADES),
        BitField('touch_right', 2, FORCE_GRADES),
    ),
    BitLayout.of(BitField('move', 1, ('stop', 'move')), BitField('direction', 3, DIRECTIONS)),
)

Finger = tuple[tuple[float, float], float, tuple[float, float], float]

# finger: base (x, y), mounting direction (deg), start fingertip (x, y), elbow side (+1/-1)
# (the four fingers are the first one turned by 0, 180, 90 and 270 degrees about the goal)
DEFAULT_FINGERS: tuple[Finger, ...] = (
    ((-200.0, 0.0), 0.0, (-150.0, 150.0), -1.0),  # hand 1, left finger
    ((200.0, 0.0), 180.0, (150.0, -150.0), -1.0),  # hand 1, right finger
    ((0.0, -200.0), 90.0, (-150.0, -150.0), -1.0),  # hand 2, lower finger
    ((0.0, 200.0), 270.0, (150.0, 150.0), -1.0),  # hand 2, upper finger
)

DIRECTION_ANGLES = np.radians(45.0 * np.arange(8))  # of A2..A4 = 0..7 from 000, counter-clockwise [rad]
# unit vectors of the 8 directions A2..A4 = 0..7 in the world frame (000 = +x), as complex numbers
DIRECTION_UNITS = unit_vectors(DIRECTION_ANGLES)
DIRECTION_FRAMES = ('finger', 'world')


@dataclass(frozen=True, kw_only=True)
class HandParams(TaskParams):
    """Parameters of the multi-fingered hand task."""

    READINGS: ClassVar[dict[str, Any]] = {'direction_frame': 'world'}

    # reading: the frame of the directions A2..A4 (module docstring)
    direction_frame: str = 'finger'
    # fingers
    link_lengths: tuple[float, float] = (160.0, 120.0)  # ours (docs/design.md)
    base_joint_limits_deg: tuple[float, float] = (-150.0, 150.0)  # ours, about the mounting direction
    elbow_limits_deg: tuple[float, float] = (10.0, 160.0)  # ours, magnitude; the side comes from the finger
    fingers: tuple[Finger, ...] = DEFAULT_FINGERS  # ours: see DEFAULT_FINGERS
    fingertip_radius: float = 15.0  # ours
    fingertip_speed: float = 5.0  # ours: px/frame when A1 = move
    dls_damping: float = 10.0  # ours: damping of the Jacobian inverse [px]
    joint_max_force: float = 500.0  # ours: motor force limit [N m]
    link_mass: float = 0.2  # ours [kg]
    # tactile elements S1..S6 (3 elements x 2 bits)
    element_angles_deg: tuple[float, float, float] = (45.0, 0.0, -45.0)  # ours: left, centre, right
    element_half_width_deg: float = 22.5  # ours: each element's sector
    force_thresholds: tuple[float, float, float] = (0.02, 0.5, 2.0)  # ours [N]: light, medium, strong
    # object: a disk
    object_radius: float = 30.0  # ours
    object_mass: float = 0.3  # ours [kg]
    object_damping: float = 0.99  # ours: speed share lost per second
    contact_friction: float = 0.8  # ours: fingertip-object friction (grasping)
    start_ring_radius: float = 120.0  # ours: 8 start positions on this circle
    start_angle_offset_deg: float = 22.5  # ours: between the fingers' axes
    start_count: int = 8  # paper: 8 initial positions
    goal_radius: float = 40.0  # ours: the central goal circle
    # time and fitness
    scoring: ScoringParams = field(default_factory=lambda: ScoringParams(k2=1600.0))  # paper's K2 unreadable
    frame_seconds: float = 0.1  # ours
    metres_per_px: float = 1 / 128  # ours: a power of 2, so px -> m -> px is exact

    def __post_init__(self) -> None:
        self.require_choice('direction_frame', DIRECTION_FRAMES)
        if self.start_count < 1:
            raise ValueError('start_count must be >= 1')
        if len(self.force_thresholds) != 3 or list(self.force_thresholds) != sorted(self.force_thresholds):
            raise ValueError('force_thresholds needs 3 increasing values')
        if len(self.element_angles_deg) != 3:
            raise ValueError('element_angles_deg needs 3 values (the table has 3 tactile elements)')
        if not 0.0 <= self.object_damping < 1.0:
            raise ValueError('object_damping must be in [0, 1)')
        if len(self.link_lengths) != 2 or any(length <= 0 for length in self.link_lengths):
            raise ValueError('link lengths must be 2 positive values')
        if not self.fingers:
            raise ValueError('fingers needs at least one finger')
        self.require_positive(
            'fingertip_radius',
            'object_radius',
            'goal_radius',
            'link_mass',
            'object_mass',
            'frame_seconds',
            'metres_per_px',
        )

    @property
    def episodes(self) -> int:
        """Episodes per evaluation: one per initial object position."""
        return self.start_count

    def agent_counts(self) -> range:
        """1 .. the number of fingers (2 = one hand, 4 = two hands)."""
        return range(1, len(self.fingers) + 1)

    def check_agents(self, agents: int) -> None:
        """ValueError unless ``agents`` fingers exist and each can start where it should, within its limits."""
        if agents not in self.agent_counts():
            raise ValueError(f'agents must be 1..{len(self.fingers)} (2 = one hand, 4 = two hands), got {agents}')
        self.start_joint_angles(agents)

    def object_start(self, episode: int) -> tuple[float, float]:
        """Initial object position of an episode."""
        a = math.radians(self.start_angle_offset_deg + 360.0 * (episode % self.start_count) / self.start_count)
        s, c = sin_cos(a)
        return (self.start_ring_radius * c, self.start_ring_radius * s)

    def finger_layout(self, agents: int) -> list[tuple[tuple[float, float], float, tuple[float, float], float]]:
        """(base, mount rad, start tip, elbow sign) of the first ``agents`` fingers (2 = one hand)."""
        if agents not in self.agent_counts():
            raise ValueError(f'agents must be 1..{len(self.fingers)} (2 = one hand, 4 = two hands), got {agents}')
        return [
            ((float(b[0]), float(b[1])), math.radians(m), (float(t[0]), float(t[1])), float(e))
            for b, m, t, e in self.fingers[:agents]
        ]

    def joint_limits(self, agents: int) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """(low, high) joint angles [rad] of each finger, (agents, 2) each: base joint, then elbow."""
        lo1, hi1 = np.radians(self.base_joint_limits_deg)
        low, high = [], []
        for _, _, _, elbow in self.finger_layout(agents):
            lo2, hi2 = sorted(elbow * np.radians(self.elbow_limits_deg))
            low.append((lo1, lo2))
            high.append((hi1, hi2))
        return np.array(low), np.array(high)

    def direction_units(self, agents: int) -> npt.NDArray[np.complex128]:
        """Unit vectors (agents, 8) of each fingertip's 8 directions in the world frame, per ``direction_frame``."""
        if self.direction_frame == 'world':
            return np.repeat(DIRECTION_UNITS[None], agents, axis=0)
        mounts = np.array([mount for _, mount, _, _ in self.finger_layout(agents)])
        return unit_vectors(DIRECTION_ANGLES[None, :] + mounts[:, None])

    def start_joint_angles(self, agents: int) -> npt.NDArray[np.float64]:
        """Joint angles (agents, 2) [rad] of the start pose; ValueError if one is unreachable or past a limit."""
        l1, l2 = self.link_lengths
        layout = self.finger_layout(agents)
        start_q = np.array([inverse(np.array(b), m, l1, l2, np.array(t), e) for b, m, t, e in layout])
        low, high = self.joint_limits(agents)
        for q, lo, hi in zip(start_q, low, high, strict=True):
            if not (lo[0] <= q[0] <= hi[0] and lo[1] <= q[1] <= hi[1]):
                raise ValueError(f'a finger start pose {np.degrees(q).round(1)} deg is outside its joint limits')
        return start_q


def tactile_grades(forces: npt.ArrayLike, thresholds: npt.ArrayLike) -> npt.NDArray[np.intp]:
    """Tactile grades 0 none .. 3 strong of summed normal forces [N], by the 3 increasing ``thresholds``."""
    return np.searchsorted(np.asarray(thresholds), forces, side='right')


def tactile_bits(grades: npt.NDArray[np.integer]) -> npt.NDArray[np.uint8]:
    """Sensor bits (..., 6) of the three elements' grades (..., 3), each grade's 2 bits MSB first."""
    bits = np.stack([grades >> 1, grades & 1], axis=-1)
    return bits.reshape(*grades.shape[:-1], 2 * grades.shape[-1]).astype(np.uint8)


def fingertip_velocity(
    actuator_bits: npt.NDArray[np.integer], speed: float, units: npt.NDArray[np.complex128] = DIRECTION_UNITS
) -> npt.NDArray[np.float64]:
    """Fingertip velocity (..., k, 2) [px/frame] that actuator bits (..., k, 4) ask for: A1 move, A2..A4 direction.

    ``units`` (k, 8) or (8,): each fingertip's 8 direction vectors in the world frame
    (:meth:`HandParams.direction_units`; default: the world frame for all).
    """
    move = actuator_bits[..., 0].astype(np.float64)
    direction = actuator_bits[..., 1] * 4 + actuator_bits[..., 2] * 2 + actuator_bits[..., 3]
    chosen = units[direction] if units.ndim == 1 else units[np.arange(len(units)), direction]
    v = chosen * (speed * move)
    return np.stack([v.real, v.imag], axis=-1)


def finger_joint_velocities(
    q: npt.NDArray[np.float64], actuator_bits: npt.NDArray[np.integer], params: HandParams, finger: int
) -> npt.NDArray[np.float64]:
    """Joint velocities [rad/s] (2,) of finger ``finger`` (0-based) at joint angles ``q`` for its table's bits.

    The fingertip velocity the bits choose, through damped least squares,
    cut so that no joint passes its limit within a frame: the simulator's step.
    """
    layout = params.finger_layout(finger + 1)[finger]
    low, high = params.joint_limits(finger + 1)
    l1, l2 = params.link_lengths
    units = params.direction_units(finger + 1)[finger]
    velocity = fingertip_velocity(np.asarray(actuator_bits)[None], params.fingertip_speed, units)
    step = limited_joint_step(
        np.array([layout[1]]),
        l1,
        l2,
        np.asarray(q, dtype=np.float64)[None],
        velocity,
        params.dls_damping,
        low[finger][None],
        high[finger][None],
    )
    velocities: npt.NDArray[np.float64] = step[0] / params.frame_seconds
    return velocities
