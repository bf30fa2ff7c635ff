"""The collective transport task: 1..8 mobile robots push a light-emitting object to a goal.

Table (n = 5, m = 4, G = 128): IR S1 front, S2 at +45 deg (left), S3 at
-45 deg (right), photo S4 left, S5 right; each wheel a 2-bit speed 00 stop,
01 slow, 10 medium, 11 fast.

Two structural readings of the paper are parameters too (the text does not
settle them by numbers, and each decides a behaviour it describes):

* ``robot_contact``: ``block`` (the default) -- a robot cannot move another
  robot: a move that would run into one stops at contact, and two robots
  that would meet both stay, so robots meeting head-on stall; robots still
  push the object. Chosen because the IR sensors "detect walls and other
  objects" (robots are obstacles), "the agents sometimes obstruct each
  other", and the team conveys the object "through cooperative work", none
  of which can happen where one robot shoves another aside. A move that
  stops at contact, rather than a finite motor force: the paper's simulator
  is a planar field of pixels whose robots move by speed levels (its wheels
  are "stop, slow, medium and fast", not forces), and it gives no force or
  mass from which a force model could take its numbers. ``shove``: each
  robot's velocity is set every frame and the physics resolves robot-robot
  contacts, so a robot shoves another with unlimited force (the model
  before readings).
* ``photo_occlusion``: ``false`` (the default) -- the photo sensors see the
  light through robots; ``true`` -- a robot between a photo sensor and a
  light source hides it. The text says only that the photo sensors "detect
  the light intensity of the fixed range that is irradiated by the
  transportation object and the goal", so this stays a sensitivity reading.

Every number of the task is a named parameter of :class:`CollectiveParams`
with its default. Units are the paper's pixels (the field is 800 x 800 px,
origin at its centre) and frames. Defaults marked "paper" are in the source
text; those marked "ours" stand for numbers the text lost or never gave
(docs/design.md, section 2). The physics lives in ebts_sim.collective.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
import numpy.typing as npt

from ..portable_math import atan2_scalar, sin_cos
from ..spec import BitField, BitLayout, TableSpec
from .params import TaskParams
from .scoring import ScoringParams

WHEEL_SPEEDS = ('stop', 'slow', 'medium', 'fast')

COLLECTIVE = TableSpec(
    'collective',
    BitLayout.of('ir_front', 'ir_left', 'ir_right', 'photo_left', 'photo_right'),
    BitLayout.of(BitField('left_wheel', 2, WHEEL_SPEEDS), BitField('right_wheel', 2, WHEEL_SPEEDS)),
)

MAX_ROBOTS = 8  # the four corners, then the middles of the four sides
ROBOT_CONTACTS = ('block', 'shove')


@dataclass(frozen=True, kw_only=True)
class CollectiveParams(TaskParams):
    """Parameters of the collective transport task."""

    READINGS: ClassVar[dict[str, Any]] = {'robot_contact': 'shove', 'photo_occlusion': False}

    # readings (module docstring)
    robot_contact: str = 'block'
    photo_occlusion: bool = False
    # field
    field_half_size: float = 400.0  # paper: 800 x 800 px field, origin at the centre
    wall_thickness: float = 20.0  # ours
    # robots
    robot_radius: float = 20.0  # ours
    wheel_speeds: tuple[float, float, float, float] = (0.0, 2.0, 4.0, 6.0)  # ours: px/frame for 00/01/10/11
    start_offset: float = 330.0  # ours: agents start at (+-330, +-330), facing the centre
    # ours: which start spots (No.1..No.8, see start_poses) the agents take, in agent order; () = No.1, No.2, ...
    # (the paper's 2-agent figure is lost; e.g. (1, 4) puts the two on a diagonal)
    start_spots: tuple[int, ...] = ()
    robot_mass: float = 1.0  # ours [kg]; robots are velocity-driven, mass only weighs contacts
    # IR sensors S1..S3
    ir_angles_deg: tuple[float, float, float] = (0.0, 45.0, -45.0)  # paper: front, +45 deg, -45 deg
    ir_range: float = 60.0  # ours: ray length beyond the rim [px]
    # photo sensors S4 (left), S5 (right)
    photo_axes_deg: tuple[float, float] = (30.0, -30.0)  # ours
    photo_half_width_deg: float = 45.0  # ours
    photo_range: float = 500.0  # ours [px]
    # object
    object_radius: float = 30.0  # ours
    object_mass: float = 0.5  # ours [kg]
    object_damping: float = 0.99  # ours: share of its speed the object loses per second (planar friction)
    # goals: one per episode
    goal_ring_radius: float = 250.0  # ours: 8 goals on this circle (paper Fig. 8b)
    goal_count: int = 8  # paper
    goal_radius: float = 40.0  # ours: the goal area
    # time and fitness
    scoring: ScoringParams = field(default_factory=ScoringParams)  # K1, d_min, K2, 180 + 90 frames
    # simulation
    frame_seconds: float = 0.1  # ours: physics time per frame
    metres_per_px: float = 0.01  # ours: PyBullet works in metres

    def __post_init__(self) -> None:
        self.require_choice('robot_contact', ROBOT_CONTACTS)
        if self.goal_count < 1:
            raise ValueError('goal_count must be >= 1')
        if len(self.wheel_speeds) != 4:
            raise ValueError('wheel_speeds needs 4 values (00, 01, 10, 11)')
        if len(self.ir_angles_deg) != 3 or len(self.photo_axes_deg) != 2:
            raise ValueError('ir_angles_deg needs 3 values and photo_axes_deg 2 (the table has 3 IR and 2 photo bits)')
        if not 0.0 <= self.object_damping < 1.0:
            raise ValueError('object_damping must be in [0, 1)')
        self.require_positive(
            'field_half_size',
            'robot_radius',
            'ir_range',
            'photo_range',
            'object_radius',
            'goal_radius',
            'robot_mass',
            'object_mass',
            'frame_seconds',
            'metres_per_px',
        )
        inner = self.field_half_size - self.robot_radius
        if not 0 < self.start_offset <= inner:
            raise ValueError(f'start_offset must be in (0, {inner}]')
        spots = self.start_spots
        if any(isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= MAX_ROBOTS for n in spots):
            raise ValueError(f'start_spots must be spot numbers 1..{MAX_ROBOTS}, got {list(spots)}')
        if len(set(spots)) != len(spots):
            raise ValueError(f'start_spots must not repeat a spot, got {list(spots)}')

    def check_agents(self, agents: int) -> None:
        """ValueError unless ``agents`` robots fit (and ``start_spots``, when given, names one spot each)."""
        super().check_agents(agents)
        if self.start_spots and len(self.start_spots) != agents:
            raise ValueError(f'start_spots names {len(self.start_spots)} spots for {agents} robots')

    @property
    def episodes(self) -> int:
        """Episodes per evaluation: one per goal."""
        return self.goal_count

    def agent_counts(self) -> range:
        """1..8 robots."""
        return range(1, MAX_ROBOTS + 1)

    def goal(self, episode: int) -> tuple[float, float]:
        """Goal position of an episode: every 360/goal_count degrees, episode 0 on +x."""
        angle = 2 * math.pi * (episode % self.goal_count) / self.goal_count
        s, c = sin_cos(angle)
        return (self.goal_ring_radius * c, self.goal_ring_radius * s)

    def start_poses(self, agents: int) -> list[tuple[float, float, float]]:
        """(x, y, heading) of each agent, facing the centre.

        No.1 top-left, No.2 bottom-left, No.3 top-right, No.4 bottom-right,
        then the middles of the left, right, top and bottom sides (No.5-No.8);
        ``start_spots`` picks others.
        """
        self.check_agents(agents)
        o = self.start_offset
        spots = [(-o, o), (-o, -o), (o, o), (o, -o), (-o, 0.0), (o, 0.0), (0.0, o), (0.0, -o)]
        chosen = [spots[n - 1] for n in self.start_spots] if self.start_spots else spots[:agents]
        return [(x, y, atan2_scalar(-y, -x)) for x, y in chosen]


def wheel_speeds(
    actuator_bits: npt.NDArray[np.integer], speeds: npt.NDArray[np.float64]
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """(left, right) wheel speeds [px/frame] that actuator bits (..., 4) select from the 4 ``speeds``."""
    left = speeds[actuator_bits[..., 0] * 2 + actuator_bits[..., 1]]
    right = speeds[actuator_bits[..., 2] * 2 + actuator_bits[..., 3]]
    return left, right


def ir_bit(range_m: float, max_range_m: float) -> int | None:
    """The IR bit of a ``sensor_msgs/Range`` reading [m beyond the rim], or None if it is invalid.

    REP 117: -inf means detected (1), +inf nothing in range (0), NaN invalid
    (None); a finite range is 1 within ``max_range_m`` and 0 beyond it.
    """
    if math.isnan(range_m):
        return None
    if range_m == -math.inf:
        return 1
    return 1 if range_m <= max_range_m else 0


def light_bit(lux: float, threshold: float) -> int | None:
    """The photo bit of a ``sensor_msgs/Illuminance`` reading [lx]: 1 above ``threshold``; None if invalid."""
    if math.isnan(lux) or lux < 0:
        return None
    return 1 if lux > threshold else 0


def drive_command(actuator_bits: npt.NDArray[np.integer], params: CollectiveParams) -> tuple[float, float]:
    """(forward speed [m/s], turn rate [rad/s]) of the differential drive the wheel levels choose.

    The evaluator's kinematics: forward = mean of the wheels, turn = their
    difference over the axle (the robot's diameter), per frame of ``frame_seconds``.
    """
    left, right = wheel_speeds(np.asarray(actuator_bits), np.asarray(params.wheel_speeds, dtype=np.float64))
    forward = float((left + right) * 0.5) * params.metres_per_px / params.frame_seconds
    turn = float((right - left) / (2.0 * params.robot_radius)) / params.frame_seconds
    return forward, turn
