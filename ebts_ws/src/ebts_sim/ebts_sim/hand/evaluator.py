"""Batched evaluation of behavior tables on the multi-fingered hand task.

Sensing (per fingertip, S1..S6 = three 2-bit force grades, table order):
the object's contact points (one getContactPoints call per arena) are
assigned to the fingertip they touch and to the tactile element whose sector
(``element_angles_deg`` about the distal link's direction, +-
``element_half_width_deg``) holds the contact normal; each element's summed
normal force is graded 0 none / 1 light / 2 medium / 3 strong by
``force_thresholds``. Contacts outside the three sectors (the back of the
fingertip) are not felt.

Actuation: A1 = 1 moves the fingertip at ``fingertip_speed`` px/frame in the
direction A2..A4 (000, then counter-clockwise in 45 deg steps: our reading
of the paper's Table 2; 000 is the finger's mounting direction or +x, as
``direction_frame`` says); A1 = 0 holds it. The fingertip velocity
becomes joint steps through the Jacobian within the joint limits and the
fingertip speed (``limited_joint_step``), and the joints' velocity motors
drive the fingers. A finger that touches nothing then stays within its
limits by itself (by 0.01 deg, the motors' tracking error). PyBullet's own
joint limits are soft in a multibody, though: a finger pushed by another
finger or by the object can be carried past a limit (none of substeps,
solver iterations, ERP, contact stiffness, joint limit force or a weaker
motor holds them). So a joint that ends a frame past its limit is put back
on it, at rest: a mechanical stop. ``last_overshoot`` says by how much the
dynamics had carried each joint past, before the stop.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
import pybullet as pb

from ebts_ga.core import portable_math
from ebts_ga.core.tasks.finger_kinematics import forward, limited_joint_step
from ebts_ga.core.tasks.hand import HAND, HandParams, fingertip_velocity, tactile_bits, tactile_grades

from ..batch_evaluator import BatchEvaluator
from .world import HandWorld

if TYPE_CHECKING:  # drawing is imported only when a picture is asked for
    from ..render import DrawFrame, View


class HandEvaluator(BatchEvaluator):
    """Evaluates genomes on the hand task; one PyBullet world, many arenas."""

    spec = HAND

    def __init__(self, agents: int = 2, params: HandParams | None = None):
        self.params = params or HandParams()
        self.params.check_agents(agents)
        self.agents = agents
        self.scoring = self.params.scoring
        self.goal_radius = self.params.goal_radius
        self.episodes_per_evaluation = self.params.start_count
        self.world = HandWorld(self.params, agents)
        p = self.params
        layout = self.world.layout
        self._bases = np.array([b for b, _, _, _ in layout])  # (k, 2) px
        self._mounts = np.array([m for _, m, _, _ in layout])  # (k,)
        self._l1, self._l2 = p.link_lengths
        self.q_low, self.q_high = p.joint_limits(agents)  # (k, 2) each
        element_angles = np.radians(np.array(p.element_angles_deg))
        units = portable_math.unit_vectors(element_angles)
        self._element_units = np.stack([units.real, units.imag], axis=-1)  # (3, 2)
        self._half_width_cos = portable_math.sin_cos(math.radians(p.element_half_width_deg))[1]
        self._thresholds = np.array(p.force_thresholds)
        self._direction_units = p.direction_units(agents)  # (k, 8): each fingertip's directions, world frame
        self.last_forces: np.ndarray = np.zeros(0)  # raw: summed normal force per element (A, k, 3) [N]
        self.last_overshoot: np.ndarray = np.zeros(0)  # rad past a limit after the last step, before the stop (A, k, 2)

    # -- BatchEvaluator ------------------------------------------------------------------------
    def _begin(self, episodes: Sequence[int]) -> None:
        p, w = self.params, self.world
        a = len(episodes)
        w.ensure_arenas(a)
        starts = [p.object_start(e) for e in episodes]
        for arena, xy in enumerate(starts):
            w.reset_arena(arena, xy)
        self._q = np.repeat(w.start_q[None], a, axis=0)  # (A, k, 2)
        self._obj = np.array(starts, dtype=np.float64).reshape(a, 2)
        self._hand_ids = [int(b) for b in w.hands[:a]]
        self._object_ids = [int(b) for b in w.objects[:a]]
        k = self.agents
        # (body, fingertip link) -> arena * k + finger
        self._finger_slot = {
            (body, link): arena * k + i
            for arena, body in enumerate(self._hand_ids)
            for i, link in enumerate(w.distal_links)
        }
        self.last_forces = np.zeros((a, self.agents, 3))
        self.last_overshoot = np.zeros((a, self.agents, 2))
        self._grasp = np.zeros(a, dtype=bool)  # whether the last _sense found two fingertips grasping the object

    def _tips(self) -> tuple[np.ndarray, np.ndarray]:
        return forward(self._bases, self._mounts, self._l1, self._l2, self._q)

    def _sense(self) -> np.ndarray:
        a, k = len(self._object_ids), self.agents
        c = self.world.client
        hits = []  # (finger slot, normal x, normal y, force)
        contacts = pb.getContactPoints
        slot = self._finger_slot
        for obj in self._object_ids:
            for pt in contacts(obj, physicsClientId=c):
                finger = slot.get((pt[2], pt[4]))
                if finger is not None and pt[9] > 0.0:
                    normal = pt[7]  # on the fingertip, pointing towards the object
                    hits.append((finger, normal[0], normal[1], pt[9]))
        forces = np.zeros(a * k * 3)
        self._grasp = np.zeros(a, dtype=bool)
        if hits:
            h = np.array(hits)
            fingers = h[:, 0].astype(np.int64)
            self._grasp = self._grasping(a, fingers, h[:, 1:4])
            q = self._q.reshape(-1, 2)[fingers]
            distal = self._mounts[fingers % k] + q[:, 0] + q[:, 1]
            # the normal in the tip's frame (turned by -distal), against each element's direction: the element
            # nearest in angle has the largest dot product, and it feels a normal within its half width
            ur, ui = portable_math.cos(distal), portable_math.sin(distal)
            nr, ni = h[:, 1] * ur + h[:, 2] * ui, h[:, 2] * ur - h[:, 1] * ui
            dots = nr[:, None] * self._element_units[None, :, 0] + ni[:, None] * self._element_units[None, :, 1]
            element = np.argmax(dots, axis=1)
            length = portable_math.hypot(h[:, 1], h[:, 2])
            felt = dots[np.arange(len(h)), element] >= self._half_width_cos * length
            np.add.at(forces, fingers[felt] * 3 + element[felt], h[felt, 3])
        self.last_forces = forces.reshape(a, k, 3)
        return tactile_bits(self.grade(self.last_forces))

    def _grasping(self, arenas: int, fingers: np.ndarray, contacts: np.ndarray) -> np.ndarray:
        """Per arena: whether two fingertips touch the object with contact normals more than 90 deg apart.

        ``fingers``: each contact's finger slot (arena * k + finger); ``contacts``: its normal (x, y) and force.
        A fingertip's normal is the force-weighted sum of its contacts' normals.
        """
        k = self.agents
        summed = np.zeros((arenas * k, 2))
        np.add.at(summed, fingers, contacts[:, :2] * contacts[:, 2:3])
        normals = summed.reshape(arenas, k, 2)
        felt = np.zeros(arenas * k, dtype=bool)
        felt[fingers] = True
        touching = felt.reshape(arenas, k)
        dots = (  # n_i . n_j, written out: einsum's loops are dispatched by the CPU
            normals[:, :, None, 0] * normals[:, None, :, 0] + normals[:, :, None, 1] * normals[:, None, :, 1]
        )
        pairs = touching[:, :, None] & touching[:, None, :] & (dots < 0.0)
        return np.asarray(pairs.any(axis=(1, 2)))

    def frame_behaviour(self) -> np.ndarray:
        """Per arena: 0 robot contacts, 0 obstructions, and whether the frame's sensing found a grasp (0/1)."""
        counts = np.zeros((len(self._grasp), 3), dtype=np.int64)
        counts[:, 2] = self._grasp
        return counts

    def commands(self, actuators: np.ndarray) -> np.ndarray:
        """Joint rates [rad/s] of each finger, (A, k, 2): the chosen fingertip velocity through DLS, within limits."""
        p = self.params
        velocity = fingertip_velocity(actuators, p.fingertip_speed, self._direction_units)  # px/frame
        qdot = limited_joint_step(
            self._mounts, self._l1, self._l2, self._q, velocity, p.dls_damping, self.q_low, self.q_high
        )  # rad/frame, never past a limit
        rates: np.ndarray = qdot / p.frame_seconds
        return rates

    def apply(self, commands: np.ndarray) -> None:
        """Drive the joints at these rates for one frame, step, keep them within their limits."""
        p = self.params
        a, k = len(self._object_ids), self.agents
        rates = commands.reshape(a, 2 * k).tolist()
        c = self.world.client
        motors = pb.setJointMotorControlArray
        joints, mode, force = self.world.joints, pb.VELOCITY_CONTROL, [p.joint_max_force] * (2 * k)
        for body, rate in zip(self._hand_ids, rates, strict=True):
            motors(body, joints, mode, targetVelocities=rate, forces=force, physicsClientId=c)
        pb.stepSimulation(c)
        states = pb.getJointStates
        q = np.array([s[0] for body in self._hand_ids for s in states(body, joints, c)]).reshape(a, k, 2)
        self.last_overshoot = np.maximum(np.maximum(self.q_low - q, q - self.q_high), 0.0)
        outside = self.last_overshoot > 0.0
        if outside.any():
            q = np.clip(q, self.q_low, self.q_high)
            for arena, finger, joint in zip(*np.nonzero(outside), strict=True):
                pb.resetJointState(
                    self._hand_ids[arena],
                    joints[2 * finger + joint],
                    float(q[arena, finger, joint]),
                    0.0,
                    physicsClientId=c,
                )
        self._q = q
        pose = pb.getBasePositionAndOrientation
        xyz = np.array([pose(body, c)[0] for body in self._object_ids])
        self._obj = xyz[:, :2] / p.metres_per_px

    def raw_readings(self) -> dict[str, np.ndarray]:
        """``forces``: summed normal force on each tactile element [N]; ``q``: joint angles [rad]."""
        return {'forces': self.last_forces, 'q': self._q}

    def _goal_distance(self) -> np.ndarray:
        distance: np.ndarray = portable_math.hypot(self._obj[:, 0], self._obj[:, 1])
        return distance

    def _snapshot(self) -> list[dict[str, Any]]:
        elbows, tips = self._tips()
        distal = self._mounts[None, :] + self._q[..., 0] + self._q[..., 1]
        forces = self.last_forces if len(self.last_forces) else np.zeros((len(self._obj), self.agents, 3))
        grades = self.grade(forces)
        touching = self._fingers_touching()
        return [
            {
                'bases': self._bases.copy(),
                'elbows': elbows[i],
                'tips': tips[i],
                'distal': distal[i],
                'q': self._q[i].copy(),
                'overshoot': self.last_overshoot[i].copy(),
                'touching': touching[i],
                'grades': grades[i],
                'object': self._obj[i].copy(),
                'goal': np.zeros(2),
            }
            for i in range(len(self._obj))
        ]

    def _fingers_touching(self) -> np.ndarray:
        """(A, k) bool: which fingertips touch anything (the object, another finger) after the last step.

        The fingertip is a finger's only collision shape.
        """
        finger_of = {distal: i for i, distal in enumerate(self.world.distal_links)}
        touching = np.zeros((len(self._hand_ids), self.agents), dtype=bool)
        for arena, body in enumerate(self._hand_ids):
            for pt in pb.getContactPoints(bodyA=body, physicsClientId=self.world.client):
                for link in (pt[3], pt[4]) if pt[2] == body else (pt[3],):  # finger against finger: both touch
                    if link in finger_of:
                        touching[arena, finger_of[link]] = True
        return touching

    def grade(self, forces: np.ndarray) -> np.ndarray:
        """Tactile grades 0 none .. 3 strong of summed normal forces [N], by ``force_thresholds``."""
        return tactile_grades(forces, self._thresholds)

    def tip_positions(self) -> np.ndarray:
        """Fingertip positions of the active arenas, (A, k, 2) [px]."""
        return self._tips()[1]

    def picture(self) -> tuple[DrawFrame, View]:
        """(draw function, view) for ebts_sim.render."""
        from .render import hand_drawer, view_for

        return hand_drawer(self.params), view_for(self.params)

    def _build(self, arenas: int) -> None:
        self.world.ensure_arenas(arenas)

    def _new_world(self) -> None:
        self.world = HandWorld(self.params, self.agents, client=self.world.hand_over())

    def close(self) -> None:
        """Release the PyBullet client."""
        self.world.close()
