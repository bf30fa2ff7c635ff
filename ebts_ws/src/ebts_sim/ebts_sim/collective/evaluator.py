"""Batched evaluation of behavior tables on the collective transport task.

Sensing (per robot, S1..S5 in table order):

* S1..S3, IR: a ray from just outside the robot's rim, ``ir_range`` px long,
  at 0, +45 and -45 deg from the heading (rayTestBatch, all robots of all
  arenas in one call; only the rays that pass near a wall or a sphere are
  cast, as the others miss: see :func:`frame_numerics.ir_rays`). 1 when it
  hits a wall, another robot or the object; it starts outside the robot, so
  it never sees the robot itself.
* S4, S5, photo: 1 when a light source -- the object or the active goal, which
  the sensor cannot tell apart -- lies within ``photo_range`` px and inside
  the sensor's cone (axis heading +-30 deg, half-width 45 deg); with
  ``photo_occlusion``, only if no other robot lies across the line to it.

Actuation: the two 2-bit wheel fields select wheel speeds (px/frame); the
robot moves as a differential drive (forward speed = mean of the wheels,
turn rate = difference / axle, axle = robot diameter), its velocity set each
frame and collisions resolved by PyBullet. With ``robot_contact`` block, a
move is first cut where it would run into another robot
(:func:`frame_numerics.block_robots`), so robots push the object and stop
at each other; with shove, PyBullet resolves robot-robot contacts too.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from itertools import chain
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
import pybullet as pb

from ebts_ga.core import portable_math, row_bits
from ebts_ga.core.portable_math import sin_cos, unit_vectors
from ebts_ga.core.tasks.collective import COLLECTIVE, CollectiveParams, wheel_speeds

from ..batch_evaluator import BatchEvaluator
from ..layered_world import ZERO3
from .frame_numerics import block_robots, drive, ir_rays, robots_touch, sensor_bits, store_positions
from .world import ArenaWorld

if TYPE_CHECKING:  # drawing is imported only when a picture is asked for
    from ..render import DrawFrame, View

RAY_BATCH_LIMIT = 16384  # PyBullet's MAX_RAY_INTERSECTION_BATCH_SIZE
TOUCH_MARGIN_PX = 0.5  # robots this much farther apart than their radii still touch (blocked robots stop at 0)
REACH_MARGIN_PX = 5.0  # beyond a wall or sphere: a ray this much farther surely misses it (Bullet margins are 4 px)


class CollectiveEvaluator(BatchEvaluator):
    """Evaluates genomes on the collective task; one PyBullet world, many arenas."""

    spec = COLLECTIVE
    cast_every_ray: ClassVar[bool] = False  # True: cast every IR ray, even those that cannot hit (a test's reference)

    def __init__(self, agents: int = 2, params: CollectiveParams | None = None):
        self.params = params or CollectiveParams()
        self.params.check_agents(agents)
        self.agents = agents
        self.scoring = self.params.scoring
        self.goal_radius = self.params.goal_radius
        self.episodes_per_evaluation = self.params.goal_count
        self.world = ArenaWorld(self.params, agents)
        p = self.params
        self._ir_angles = np.radians(np.array(p.ir_angles_deg))
        self._ir_rotations = unit_vectors(self._ir_angles)
        self._photo_rotations = unit_vectors(np.radians(np.array(p.photo_axes_deg)))
        self._px_per_m = 1.0 / p.metres_per_px
        self._photo_cos = sin_cos(math.radians(p.photo_half_width_deg))[1]
        self._speeds = np.array(p.wheel_speeds, dtype=np.float64)
        self._velocity_scale = p.metres_per_px / p.frame_seconds
        self._block = p.robot_contact == 'block'
        self._contact = 2.0 * p.robot_radius  # robots' centres when they touch [px]
        self._px_per_velocity = p.frame_seconds / p.metres_per_px  # a frame's move [px] per m/s
        self._occluder_radius = p.robot_radius if p.photo_occlusion else 0.0
        # where each IR ray starts and ends, from the robot's centre [px]
        self._ray_start, self._ray_end = p.robot_radius + 0.5, p.robot_radius + p.ir_range
        # what a ray can hit (frame_numerics.ir_rays): a wall beyond this |x| or |y| [px], a body this near its line
        self._wall_near = p.field_half_size - REACH_MARGIN_PX
        self._body_reach = np.array([p.robot_radius] * agents + [p.object_radius]) + REACH_MARGIN_PX  # (k + 1,)
        # along the ray from its start, per body and robot (k + 1, k): nothing for the ray's own robot
        self._behind_start = np.where(np.eye(agents + 1, agents, dtype=bool), np.inf, -self._body_reach[:, None])
        self._beyond_tip = p.ir_range - 0.5 + self._body_reach
        codes = np.array([row_bits(c, 4) for c in range(16)], dtype=np.uint8)  # every actuator field value
        self._command_of_code = np.stack(wheel_speeds(codes, self._speeds), axis=-1)  # (16, 2)
        # The last _sense's measurements (the IR hit fractions become ranges only when asked for).
        self._fraction: np.ndarray = np.zeros(0)
        self._photo_distance: np.ndarray = np.zeros(0)

    @property
    def last_ir_range(self) -> np.ndarray:
        """Raw IR of the last ``_sense``: free distance beyond the rim [px] (``ir_range`` = nothing)."""
        p = self.params
        if not len(self._fraction):
            return np.zeros(0)
        return np.where(self._fraction <= 1.0, (p.ir_range - 0.5) * self._fraction + 0.5, p.ir_range)

    @property
    def last_photo_distance(self) -> np.ndarray:
        """Raw photo of the last ``_sense``: nearest light source in each cone [px] (inf = none)."""
        return self._photo_distance

    # -- BatchEvaluator ---------------------------------------------------------------------
    # Positions are complex numbers x + iy [px]. A frame's arithmetic (the
    # rays, the bits, the drive) is compiled (frame_numerics): as numpy calls
    # on small arrays it had a fixed cost per frame, whatever the arenas,
    # which a worker's half of a generation pays as often as the whole
    # generation in one process (docs/performance-log.md, 2026-12-21).
    def _begin(self, episodes: Sequence[int]) -> None:
        p, w = self.params, self.world
        a, k = len(episodes), self.agents
        w.ensure_arenas(a)
        starts = np.array(p.start_poses(k))  # (k, 3)
        # One array of every arena's robots, object and goal, in that order, as the
        # kernels read it (frame_numerics); the positions are views of it.
        self._bodies = np.empty((a, k + 2), dtype=np.complex128)
        self._pos: np.ndarray = self._bodies[:, :k]
        self._obj: np.ndarray = self._bodies[:, k]
        self._goal: np.ndarray = self._bodies[:, k + 1]
        self._pos[:] = starts[:, 0] + 1j * starts[:, 1]
        self._obj[:] = 0.0
        self._goal[:] = [complex(*p.goal(e)) for e in episodes]
        self._heading: np.ndarray = np.repeat(starts[None, :, 2], a, axis=0).copy()
        for arena in range(a):
            w.reset_arena(arena, starts[:, :2], (0.0, 0.0))
        self._fraction = self._photo_distance = np.zeros(0)
        self._facing = np.empty((a, k), dtype=np.complex128)  # each robot's unit direction at the last _sense
        self._vx, self._vy = np.empty(a * k), np.empty(a * k)  # each robot's velocity in the last frame [m/s]
        self.last_blocked = np.zeros((a, k), dtype=bool)  # whether another robot was in the way of the last move
        self._touch = np.zeros(a, dtype=bool)  # whether two robots touched after the last frame
        self._robot_ids = [int(b) for b in w.robots[:a].ravel()]
        # arena by arena, its robots then its object: the order of self._bodies
        self._body_ids = np.concatenate([w.robots[:a], w.objects[:a, None]], axis=1).ravel().tolist()
        rays = a * k * len(self._ir_angles)
        self._cast = np.empty(rays, dtype=bool)  # the rays the last _sense cast
        z = np.repeat(np.array([w.layer_z(i) for i in range(a)]), k * len(self._ir_angles))
        self._rays = np.empty((2, rays, 3))  # every ray's start and end [m]
        self._rays[:, :, 2] = z
        self._no_hit = np.full(rays, 2.0)  # every ray's hit fraction before casting: 2, no hit

    def _sense(self) -> np.ndarray:
        p = self.params
        a, k = self._pos.shape
        cast = self._cast
        chosen = ir_rays(
            self._heading,
            self._bodies,
            self._ir_rotations,
            self._ray_start,
            self._ray_end,
            p.metres_per_px,
            self._wall_near,
            self._body_reach,
            self._behind_start,
            self._beyond_tip,
            self.cast_every_ray,
            self._rays,
            self._facing,
            cast,
        )
        fraction = self._no_hit.copy()
        if chosen:
            rays = self._rays[:, cast]
            fraction[cast] = self._ray_fractions(rays[0], rays[1])
        self._fraction = fraction.reshape(a, k, -1)
        # new arrays each frame: a caller may keep the bits or the readings of the last one
        bits = np.empty((a, k, 5), dtype=np.uint8)
        self._photo_distance = np.empty((a, k, len(self._photo_rotations)))
        sensor_bits(
            self._fraction,
            self._facing,
            self._bodies,
            self._photo_rotations,
            p.photo_range,
            self._photo_cos,
            self._occluder_radius,
            bits,
            self._photo_distance,
        )
        return bits

    def _ray_fractions(self, ray_from: np.ndarray, ray_to: np.ndarray) -> np.ndarray:
        """Hit fraction of each ray (2.0: no hit), in batches PyBullet accepts."""
        c = self.world.client
        hits: list[Any] = []
        for i in range(0, len(ray_from), RAY_BATCH_LIMIT):
            hits += pb.rayTestBatch(
                ray_from[i : i + RAY_BATCH_LIMIT], ray_to[i : i + RAY_BATCH_LIMIT], numThreads=1, physicsClientId=c
            )
        return np.array([h[2] if h[0] >= 0 else 2.0 for h in hits])

    def commands(self, actuators: np.ndarray) -> np.ndarray:
        """(left, right) wheel speeds [px/frame] of each robot, (A, k, 2)."""
        codes = actuators[..., 0] * 8 + actuators[..., 1] * 4 + actuators[..., 2] * 2 + actuators[..., 3]
        commands: np.ndarray = self._command_of_code[codes]
        return commands

    def row_commands(self, tables: np.ndarray) -> np.ndarray:
        """Wheel speeds of every row of these tables (T, rows, 2): they depend on the actuator bits alone."""
        return self.commands(tables)

    def apply(self, commands: np.ndarray) -> None:
        """Drive the robots at these wheel speeds (A, k, 2) for one frame, step, read the poses back."""
        self._act_rows(self._motion(commands))

    def _motion(self, commands: np.ndarray) -> np.ndarray:
        """What wheel speeds (..., 2) make a robot do in a frame, (..., 3): turn [rad], half of it, speed [m/s]."""
        left, right = commands[..., 0], commands[..., 1]
        turn = (right - left) / (2.0 * self.params.robot_radius)
        return np.stack([turn, 0.5 * turn, (left + right) * (0.5 * self._velocity_scale)], axis=-1)

    def _row_actions(self, tables: np.ndarray) -> np.ndarray:
        # each row's motion once per batch, not each robot's every frame (the same numbers: _motion)
        return self._motion(self.row_commands(tables))

    def _act_rows(self, actions: np.ndarray) -> None:
        # actions: each robot's _motion (turn, half turn, speed); drive turns the headings too
        drive(np.ascontiguousarray(actions, dtype=np.float64), self._heading, self._vx, self._vy)
        block_robots(
            self._bodies, self._vx, self._vy, self._px_per_velocity, self._contact, self._block, self.last_blocked
        )
        c = self.world.client
        reset_velocity = pb.resetBaseVelocity
        for body, x, y in zip(self._robot_ids, self._vx.tolist(), self._vy.tolist(), strict=True):
            reset_velocity(body, (x, y, 0.0), ZERO3, c)
        pb.stepSimulation(c)
        pose = pb.getBasePositionAndOrientation
        xyz = np.fromiter(
            chain.from_iterable([pose(body, c)[0] for body in self._body_ids]),
            dtype=np.float64,
            count=3 * len(self._body_ids),
        ).reshape(-1, 3)
        store_positions(xyz, self._px_per_m, self._bodies)
        robots_touch(self._bodies, self.agents, self._contact + TOUCH_MARGIN_PX, self._touch)

    def frame_behaviour(self) -> np.ndarray:
        """Per arena: two robots touching after the frame (0/1), robots another was in the way of, 0 grasps."""
        counts = np.zeros((len(self._touch), 3), dtype=np.int64)
        counts[:, 0] = self._touch
        counts[:, 1] = self.last_blocked.sum(axis=1)
        return counts

    def raw_readings(self) -> dict[str, np.ndarray]:
        """The IR and photo measurements.

        ``ir_range``: free distance beyond the rim [px] (``ir_range`` = nothing);
        ``photo_distance``: nearest light source in each photo sensor's cone [px] (inf = none).
        """
        return {'ir_range': self.last_ir_range, 'photo_distance': self.last_photo_distance}

    def _goal_distance(self) -> np.ndarray:
        d = self._obj - self._goal
        distance: np.ndarray = portable_math.hypot(d.real, d.imag)
        return distance

    def _snapshot(self) -> list[dict[str, Any]]:
        # each quantity copied once for every arena, each arena's entry a row of the copy: a frame costs a few
        # array operations, not a few per arena (last_ir_range is computed anew at each access)
        def xy(z: np.ndarray) -> np.ndarray:
            return np.stack([np.real(z), np.imag(z)], axis=-1)

        robots, objects, goals, heading = xy(self._pos), xy(self._obj), xy(self._goal), self._heading.copy()
        ir_range = self.last_ir_range
        return [
            {
                'robots': robots[i],
                'heading': heading[i],
                'object': objects[i],
                'goal': goals[i],
                'ir_range': ir_range[i] if len(ir_range) else None,
            }
            for i in range(len(self._obj))
        ]

    def picture(self) -> tuple[DrawFrame, View]:
        """(draw function, view) for ebts_sim.render."""
        from .render import collective_drawer, view_for

        return collective_drawer(self.params), view_for(self.params)

    def _build(self, arenas: int) -> None:
        self.world.ensure_arenas(arenas)

    def _new_world(self) -> None:
        self.world = ArenaWorld(self.params, self.agents, client=self.world.hand_over())

    def close(self) -> None:
        """Release the PyBullet client."""
        self.world.close()
