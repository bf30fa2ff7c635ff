"""Standard sensor messages <-> a table's sensor bits, and actuator bits <-> standard commands.

One codec per kind of agent; each names the topics it reads (relative, in
the agent's namespace) and turns one complete set of readings into the
table's bits, or says why the set is unusable. The live world uses the same
codec the other way round (``encode`` readings, ``decode_command``), so what
an agent computes from the world's messages is exactly what the evaluator
computes. The conventions (docs/deployment.md, "Topics"):

Collective robot (``sensor_msgs/Range``, radiation_type INFRARED, on
``ir/front``, ``ir/left``, ``ir/right``): ``range`` is the free distance
beyond the robot's rim [m]; REP 117: -inf = detected, +inf = nothing within
``max_range``, NaN = invalid. The bit is 1 for a hit within ``ir_max_range``.
``sensor_msgs/Illuminance`` on ``light/left``, ``light/right``: the bit is 1
when ``illuminance`` [lx] exceeds ``light_threshold``. Out: ``cmd_vel``
(``geometry_msgs/TwistStamped``): linear.x [m/s] and angular.z [rad/s] of the
wheel levels the table chose.

Fingertip (``sensor_msgs/JointState`` on ``joint_states`` with the finger's
two joints, ``ebts_msgs/Tactile`` on ``tactile`` with its three elements'
normal forces [N]): the bits are the elements' force grades. Out:
``joint_velocity_controller/commands`` (``std_msgs/Float64MultiArray``):
the two joint velocities [rad/s].
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import TwistStamped
from sensor_msgs.msg import Illuminance, JointState, Range
from std_msgs.msg import Float64MultiArray

from ebts_msgs.msg import Tactile

from ..core.tasks import TaskParams
from ..core.tasks.collective import CollectiveParams, drive_command, ir_bit, light_bit, wheel_speeds
from ..core.tasks.hand import HandParams, finger_joint_velocities, tactile_bits, tactile_grades


class UnusableReadingError(ValueError):
    """A reading that cannot give a bit (NaN range, a missing joint, ...); the message says why."""


@dataclass(frozen=True)
class Decoded:
    """The sensor bits of one complete set of readings, and what the command needs of them."""

    bits: list[int]
    context: Any = None


class CollectiveCodec:
    """A mobile robot of the collective task."""

    IR_TOPICS = ('ir/front', 'ir/left', 'ir/right')
    LIGHT_TOPICS = ('light/left', 'light/right')
    COMMAND_TOPIC = 'cmd_vel'
    COMMAND_TYPE = TwistStamped

    def __init__(self, params: CollectiveParams, ir_max_range: float, light_threshold: float):
        self.params = params
        limit = ir_max_range if ir_max_range >= 0 else params.ir_range * params.metres_per_px
        # Range.range is a float32 on the wire: compare at that precision, so a reading of exactly the limit counts
        self.ir_max_range = float(np.float32(limit))
        self.light_threshold = light_threshold
        self.inputs: dict[str, type] = {
            **dict.fromkeys(self.IR_TOPICS, Range),
            **dict.fromkeys(self.LIGHT_TOPICS, Illuminance),
        }
        # the drive command of each of the 16 wheel-level pairs, and the wheel speeds [px/frame] it stands for
        speeds = np.asarray(params.wheel_speeds, dtype=np.float64)
        self._levels = []
        for bits in itertools.product((0, 1), repeat=4):
            left, right = wheel_speeds(np.array(bits), speeds)
            self._levels.append((drive_command(np.array(bits), params), np.array([left, right])))
        self._scale = np.array(
            [max(abs(t[0]) for t, _ in self._levels) or 1.0, max(abs(t[1]) for t, _ in self._levels) or 1.0]
        )

    def decode(self, readings: dict[str, Any]) -> Decoded:
        """Bits S1..S5 of a complete set of readings (UnusableReadingError if one is invalid)."""
        bits = []
        for topic in self.IR_TOPICS:
            msg = readings[topic]
            if msg.radiation_type != Range.INFRARED:
                raise UnusableReadingError(f'{topic}: radiation_type {msg.radiation_type} is not INFRARED')
            bit = ir_bit(float(msg.range), self.ir_max_range)
            if bit is None:
                raise UnusableReadingError(f'{topic}: range is NaN (invalid reading)')
            bits.append(bit)
        for topic in self.LIGHT_TOPICS:
            bit = light_bit(float(readings[topic].illuminance), self.light_threshold)
            if bit is None:
                raise UnusableReadingError(f'{topic}: illuminance {readings[topic].illuminance} is not a valid reading')
            bits.append(bit)
        return Decoded(bits)

    def encode(self, bits: np.ndarray, raw: dict[str, np.ndarray], stamp: Time, frame_id: str) -> dict[str, Any]:
        """The messages of one robot's sensors (world side): its bits (5,) and measurements."""
        p = self.params
        out: dict[str, Any] = {}
        for j, topic in enumerate(self.IR_TOPICS):
            msg = Range()
            msg.header.stamp, msg.header.frame_id = stamp, frame_id
            msg.radiation_type = Range.INFRARED
            msg.min_range, msg.max_range = 0.0, self.ir_max_range
            msg.range = float(raw['ir_range'][j]) * p.metres_per_px if bits[j] else math.inf
            out[topic] = msg
        for j, topic in enumerate(self.LIGHT_TOPICS):
            msg = Illuminance()
            msg.header.stamp, msg.header.frame_id = stamp, frame_id
            distance = max(float(raw['photo_distance'][j]), 1e-3)
            # brighter when nearer; anything in the cone is > 0 lx, nothing is 0 lx
            msg.illuminance = (p.photo_range / distance) ** 2 if bits[3 + j] else 0.0
            out[topic] = msg
        return out

    def prepare(self) -> None:
        """Nothing to compile: a robot's command is a table lookup."""

    def decode_command(self, msg: TwistStamped) -> tuple[np.ndarray, bool]:
        """(left, right) wheel speeds [px/frame] a drive command asks for, and whether it was exact.

        A command that is not one of the 16 wheel-level pairs is snapped to the nearest.
        """
        want = np.array([msg.twist.linear.x, msg.twist.angular.z], dtype=np.float64)
        if not np.all(np.isfinite(want)):
            raise UnusableReadingError(f'{self.COMMAND_TOPIC}: not finite: {want.tolist()}')
        for twist, wheels in self._levels:
            if twist == (want[0], want[1]):
                return wheels.copy(), True
        nearest = min(self._levels, key=lambda tw: float(np.abs((np.array(tw[0]) - want) / self._scale).sum()))
        return nearest[1].copy(), False

    def command(self, actuator_bits: np.ndarray, decoded: Decoded | None, stamp: Time, frame_id: str) -> TwistStamped:
        """The drive command of the wheel levels (all zero bits = stop)."""
        msg = TwistStamped()
        msg.header.stamp = stamp
        msg.header.frame_id = frame_id
        msg.twist.linear.x, msg.twist.angular.z = drive_command(actuator_bits, self.params)
        return msg

    def stop(self, stamp: Time, frame_id: str) -> TwistStamped:
        """A command that stops the robot."""
        return self.command(np.zeros(4, dtype=np.uint8), None, stamp, frame_id)


class FingertipCodec:
    """One fingertip of the hand task (finger ``finger``, 0-based, of the task's layout)."""

    JOINTS_TOPIC = 'joint_states'
    TACTILE_TOPIC = 'tactile'
    COMMAND_TOPIC = 'joint_velocity_controller/commands'
    COMMAND_TYPE = Float64MultiArray

    def __init__(self, params: HandParams, finger: int, joint_names: list[str]):
        params.check_agents(finger + 1)  # the finger exists and can start where it should
        self.params = params
        self.finger = finger
        self.joint_names = joint_names or [f'finger{finger}_base', f'finger{finger}_elbow']
        if len(self.joint_names) != 2:
            raise ValueError(f'joint_names needs the finger\'s 2 joints, got {self.joint_names}')
        self.inputs: dict[str, type] = {self.JOINTS_TOPIC: JointState, self.TACTILE_TOPIC: Tactile}

    def decode(self, readings: dict[str, Any]) -> Decoded:
        """Bits S1..S6 (three force grades) and the joint angles the command needs."""
        joints = readings[self.JOINTS_TOPIC]
        positions = dict(zip(joints.name, joints.position, strict=False))
        missing = [n for n in self.joint_names if n not in positions]
        if missing:
            raise UnusableReadingError(f'{self.JOINTS_TOPIC}: no position for {", ".join(missing)}')
        q = np.array([positions[n] for n in self.joint_names], dtype=np.float64)
        if not np.all(np.isfinite(q)):
            raise UnusableReadingError(f'{self.JOINTS_TOPIC}: joint positions {q.tolist()} are not finite')
        forces = np.asarray(readings[self.TACTILE_TOPIC].normal_forces, dtype=np.float64)
        if forces.shape != (3,) or not np.all(np.isfinite(forces)) or np.any(forces < 0):
            raise UnusableReadingError(
                f'{self.TACTILE_TOPIC}: needs 3 finite normal forces >= 0, got {forces.tolist()}'
            )
        grades = tactile_grades(forces, self.params.force_thresholds)
        return Decoded([int(b) for b in tactile_bits(grades)], q)

    def encode(self, bits: np.ndarray, raw: dict[str, np.ndarray], stamp: Time, frame_id: str) -> dict[str, Any]:
        """The messages of one fingertip's sensors (world side): its joint angles and element forces."""
        joints = JointState()
        joints.header.stamp, joints.header.frame_id = stamp, frame_id
        joints.name = list(self.joint_names)
        joints.position = [float(x) for x in raw['q']]
        tactile = Tactile()
        tactile.header.stamp, tactile.header.frame_id = stamp, frame_id
        tactile.names = ['left', 'center', 'right']
        tactile.normal_forces = [float(f) for f in raw['forces']]
        return {self.JOINTS_TOPIC: joints, self.TACTILE_TOPIC: tactile}

    def prepare(self) -> None:
        """Compute one command at the start pose, so that everything the commands use is loaded now.

        Loaded on the first frame instead (it was numba's build of the kernels, before they were compiled
        ahead of time), it made that frame's command late on a loaded host, and a lockstep world reused
        the previous command (CI: a stale first frame of a deployment).
        """
        q = self.params.start_joint_angles(self.finger + 1)[self.finger]
        finger_joint_velocities(q, np.zeros(4, dtype=np.uint8), self.params, self.finger)

    def decode_command(self, msg: Float64MultiArray) -> tuple[np.ndarray, bool]:
        """The two joint rates [rad/s] a command asks for (always exact)."""
        rates = np.asarray(msg.data, dtype=np.float64)
        if rates.shape != (2,) or not np.all(np.isfinite(rates)):
            raise UnusableReadingError(f'{self.COMMAND_TOPIC}: needs 2 finite joint rates, got {rates.tolist()}')
        return rates, True

    def command(
        self, actuator_bits: np.ndarray, decoded: Decoded | None, stamp: Time, frame_id: str
    ) -> Float64MultiArray:
        """Joint velocities [rad/s] for the bits (zero without joint angles to work from)."""
        msg = Float64MultiArray()
        if decoded is None:
            msg.data = [0.0, 0.0]
        else:
            msg.data = [
                float(v) for v in finger_joint_velocities(decoded.context, actuator_bits, self.params, self.finger)
            ]
        return msg

    def stop(self, stamp: Time, frame_id: str) -> Float64MultiArray:
        """Zero joint velocities."""
        return self.command(np.zeros(4, dtype=np.uint8), None, stamp, frame_id)


Codec = CollectiveCodec | FingertipCodec


def codec_for(
    params: TaskParams,
    index: int,
    *,
    ir_max_range: float = -1.0,
    light_threshold: float = 0.0,
    joint_names: list[str] | None = None,
) -> Codec:
    """The codec of agent ``index`` (0-based) of a task: a robot (collective) or a fingertip (hand)."""
    if isinstance(params, CollectiveParams):
        return CollectiveCodec(params, ir_max_range, light_threshold)
    if isinstance(params, HandParams):
        return FingertipCodec(params, index, joint_names or [])
    raise ValueError(f'no codec for {type(params).__name__}')


def agent_namespace(params: TaskParams, index: int) -> str:
    """The namespace of agent ``index`` (0-based) in a live world: /robot<i> or /finger<i>."""
    return f'/{"robot" if isinstance(params, CollectiveParams) else "finger"}{index + 1}'
