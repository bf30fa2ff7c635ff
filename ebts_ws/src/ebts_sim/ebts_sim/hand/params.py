"""Every number of the multi-fingered hand task, as a named parameter with its default.

Units: px (the 800 x 800 px field of the paper, origin at its centre),
frames, degrees. "paper" marks values from the source text; "ours" the ones
it lost or never gave (DESIGN.md section 2). Layout (ours, after Fig. 9):
each finger is a planar 2-link arm on a fixed base; hand 1 has its fingers'
bases left and right of the goal, hand 2 below and above it, and the
fingertips start in the four quadrants, towards the corners. Only the
fingertips touch the object (the links have no collision shape).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..scoring import ScoringParams
from ..task_params import PlainParams

# finger: base (x, y), mounting direction (deg), start fingertip (x, y), elbow side (+1/-1)
# (the four fingers are the first one turned by 0, 180, 90 and 270 degrees about the goal)
DEFAULT_FINGERS = (
    ((-200.0, 0.0), 0.0, (-150.0, 150.0), -1.0),     # hand 1, left finger
    ((200.0, 0.0), 180.0, (150.0, -150.0), -1.0),    # hand 1, right finger
    ((0.0, -200.0), 90.0, (-150.0, -150.0), -1.0),   # hand 2, lower finger
    ((0.0, 200.0), 270.0, (150.0, 150.0), -1.0),     # hand 2, upper finger
)


@dataclass(frozen=True, kw_only=True)
class HandParams(PlainParams):
    """Parameters of the multi-fingered hand task."""

    # fingers
    link_lengths: tuple[float, float] = (160.0, 120.0)       # ours (DESIGN.md)
    base_joint_limits_deg: tuple[float, float] = (-150.0, 150.0)  # ours, about the mounting direction
    elbow_limits_deg: tuple[float, float] = (10.0, 160.0)    # ours, magnitude; the side comes from the finger
    fingers: tuple = DEFAULT_FINGERS                          # ours: see DEFAULT_FINGERS
    fingertip_radius: float = 15.0                            # ours
    fingertip_speed: float = 5.0                              # ours: px/frame when A1 = move
    dls_damping: float = 10.0                                 # ours: damping of the Jacobian inverse [px]
    joint_max_force: float = 500.0                            # ours: motor force limit [N m]
    link_mass: float = 0.2                                    # ours [kg]
    # tactile elements S1..S6 (3 elements x 2 bits)
    element_angles_deg: tuple[float, float, float] = (45.0, 0.0, -45.0)  # ours: left, centre, right
    element_half_width_deg: float = 22.5                      # ours: each element's sector
    force_thresholds: tuple[float, float, float] = (0.02, 0.5, 2.0)  # ours [N]: light, medium, strong
    # object: a disk
    object_radius: float = 30.0                               # ours
    object_mass: float = 0.3                                  # ours [kg]
    object_damping: float = 0.99                              # ours: speed share lost per second
    contact_friction: float = 0.8                             # ours: fingertip-object friction (grasping)
    start_ring_radius: float = 120.0                          # ours: 8 start positions on this circle
    start_angle_offset_deg: float = 22.5                      # ours: between the fingers' axes
    start_count: int = 8                                      # paper: 8 initial positions
    goal_radius: float = 40.0                                 # ours: the central goal circle
    # time and fitness
    scoring: ScoringParams = field(default_factory=lambda: ScoringParams(k2=1600.0))  # paper's K2 unreadable
    frame_seconds: float = 0.1                                # ours
    metres_per_px: float = 1 / 128                            # ours: a power of 2, so px -> m -> px is exact

    def __post_init__(self) -> None:
        if self.start_count < 1:
            raise ValueError('start_count must be >= 1')
        if len(self.force_thresholds) != 3 or list(self.force_thresholds) != sorted(self.force_thresholds):
            raise ValueError('force_thresholds needs 3 increasing values')
        if not 0.0 <= self.object_damping < 1.0:
            raise ValueError('object_damping must be in [0, 1)')
        if any(length <= 0 for length in self.link_lengths):
            raise ValueError('link lengths must be positive')

    def object_start(self, episode: int) -> tuple[float, float]:
        """Initial object position of an episode."""
        a = math.radians(self.start_angle_offset_deg + 360.0 * (episode % self.start_count) / self.start_count)
        return (self.start_ring_radius * math.cos(a), self.start_ring_radius * math.sin(a))

    def finger_layout(self, agents: int) -> list[tuple]:
        """(base, mount rad, start tip, elbow sign) of the first ``agents`` fingers (2 = one hand)."""
        if not 1 <= agents <= len(self.fingers):
            raise ValueError(f'agents must be 1..{len(self.fingers)} (2 = one hand, 4 = two hands), got {agents}')
        return [(tuple(b), math.radians(m), tuple(t), float(e)) for b, m, t, e in self.fingers[:agents]]
