"""Every number of the collective task, as a named parameter with its default.

Units are the paper's pixels (the field is 800 x 800 px, origin at its centre)
and frames. Defaults marked "paper" are in the source text; those marked
"ours" stand for numbers the text lost or never gave (DESIGN.md section 2).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..scoring import ScoringParams
from ..task_params import PlainParams


@dataclass(frozen=True, kw_only=True)
class CollectiveParams(PlainParams):
    """Parameters of the collective transport task."""

    # field
    field_half_size: float = 400.0        # paper: 800 x 800 px field, origin at the centre
    wall_thickness: float = 20.0          # ours
    # robots
    robot_radius: float = 20.0            # ours
    wheel_speeds: tuple[float, float, float, float] = (0.0, 2.0, 4.0, 6.0)  # ours: px/frame for 00/01/10/11
    start_offset: float = 330.0           # ours: agents start at (+-330, +-330), facing the centre
    robot_mass: float = 1.0               # ours [kg]; robots are velocity-driven, mass only weighs contacts
    # IR sensors S1..S3
    ir_angles_deg: tuple[float, float, float] = (0.0, 45.0, -45.0)  # paper: front, +45 deg, -45 deg
    ir_range: float = 60.0                # ours: ray length beyond the rim [px]
    # photo sensors S4 (left), S5 (right)
    photo_axes_deg: tuple[float, float] = (30.0, -30.0)  # ours
    photo_half_width_deg: float = 45.0    # ours
    photo_range: float = 500.0            # ours [px]
    # object
    object_radius: float = 30.0           # ours
    object_mass: float = 0.5              # ours [kg]
    object_damping: float = 0.99          # ours: share of its speed the object loses per second (planar friction)
    # goals: one per episode
    goal_ring_radius: float = 250.0       # ours: 8 goals on this circle (paper Fig. 8b)
    goal_count: int = 8                   # paper
    goal_radius: float = 40.0             # ours: the goal area
    # time and fitness
    scoring: ScoringParams = field(default_factory=ScoringParams)  # K1, d_min, K2, 180 + 90 frames
    # simulation
    frame_seconds: float = 0.1            # ours: physics time per frame
    metres_per_px: float = 0.01           # ours: PyBullet works in metres

    def __post_init__(self) -> None:
        if self.goal_count < 1:
            raise ValueError('goal_count must be >= 1')
        if len(self.wheel_speeds) != 4:
            raise ValueError('wheel_speeds needs 4 values (00, 01, 10, 11)')
        if not 0.0 <= self.object_damping < 1.0:
            raise ValueError('object_damping must be in [0, 1)')
        inner = self.field_half_size - self.robot_radius
        if not 0 < self.start_offset <= inner:
            raise ValueError(f'start_offset must be in (0, {inner}]')

    def goal(self, episode: int) -> tuple[float, float]:
        """Goal position of an episode: every 360/goal_count degrees, episode 0 on +x."""
        angle = 2 * math.pi * (episode % self.goal_count) / self.goal_count
        return (self.goal_ring_radius * math.cos(angle), self.goal_ring_radius * math.sin(angle))

    def start_poses(self, agents: int) -> list[tuple[float, float, float]]:
        """(x, y, heading) of each agent: No.1 top-left, No.2 bottom-left, No.3 top-right,
        No.4 bottom-right, then the middles of the left, right, top and bottom sides."""
        if not 1 <= agents <= 8:
            raise ValueError(f'agents must be 1..8, got {agents}')
        o = self.start_offset
        spots = [(-o, o), (-o, -o), (o, o), (o, -o), (-o, 0.0), (o, 0.0), (0.0, o), (0.0, -o)]
        return [(x, y, math.atan2(-y, -x)) for x, y in spots[:agents]]
