"""The PyBullet world of the hand task: many arenas, one DIRECT client.

Each finger is a real multibody loaded from a generated URDF: a fixed base,
two revolute joints about z with limits (PyBullet enforces them as joint
limit constraints), velocity motors, and a sphere collision shape at the end
of the second link -- the fingertip, the only part that touches. The object
is a disk (a sphere in the plane) with contact friction, so fingertips can
push it and pinch it. See ebts_sim.layered_world for why arenas stacked in z
compute identically.
"""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

import numpy as np
import pybullet as pb

from ebts_ga.core.tasks.hand import HandParams

from ..layered_world import IDENTITY, LayeredWorld


def hands_urdf(params: HandParams, layout: list[tuple[tuple[float, float], float, tuple[float, float], float]]) -> str:
    """URDF text of all fingers of an arena as one multibody (metres, radians).

    A massless fixed "palm" at the arena's origin carries, for each finger,
    a proximal link on a revolute joint at the finger's base (turned to its
    mounting direction) and a distal link on a revolute elbow joint; the
    distal link ends in the fingertip sphere, its only collision shape. One
    body per arena keeps PyBullet calls per frame at one motor command and one
    joint-state read, whatever the number of fingers.
    """
    s = params.metres_per_px
    l1, l2 = (length * s for length in params.link_lengths)
    lo1, hi1 = (math.radians(a) for a in params.base_joint_limits_deg)
    e_lo, e_hi = (math.radians(a) for a in params.elbow_limits_deg)
    m = params.link_mass
    r = params.fingertip_radius * s
    f = params.joint_max_force

    def inertial(length: float) -> str:
        i = m * length * length / 12 + 1e-6
        return (
            f'<inertial><origin xyz="{length / 2} 0 0"/><mass value="{m}"/>'
            f'<inertia ixx="1e-6" iyy="{i}" izz="{i}" ixy="0" ixz="0" iyz="0"/></inertial>'
        )

    parts = [
        '<?xml version="1.0"?>',
        '<robot name="ebts_hands">',
        '  <link name="palm"><inertial><mass value="0"/>'
        '<inertia ixx="0" iyy="0" izz="0" ixy="0" ixz="0" iyz="0"/></inertial></link>',
    ]
    for i, (base, mount, _, elbow) in enumerate(layout):
        lo2, hi2 = (e_lo, e_hi) if elbow > 0 else (-e_hi, -e_lo)
        parts.append(f"""  <joint name="finger{i}_base" type="revolute">
    <parent link="palm"/><child link="finger{i}_proximal"/>
    <origin xyz="{base[0] * s} {base[1] * s} 0" rpy="0 0 {mount}"/>
    <axis xyz="0 0 1"/><limit lower="{lo1}" upper="{hi1}" effort="{f}" velocity="100"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="finger{i}_proximal">{inertial(l1)}</link>
  <joint name="finger{i}_elbow" type="revolute">
    <parent link="finger{i}_proximal"/><child link="finger{i}_distal"/><origin xyz="{l1} 0 0"/>
    <axis xyz="0 0 1"/><limit lower="{lo2}" upper="{hi2}" effort="{f}" velocity="100"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="finger{i}_distal">{inertial(l2)}
    <collision><origin xyz="{l2} 0 0"/><geometry><sphere radius="{r}"/></geometry></collision>
  </link>""")
    parts.append('</robot>')
    return '\n'.join(parts) + '\n'


class HandWorld(LayeredWorld):
    """Hand-task arenas in one DIRECT PyBullet client: per arena one multibody of all fingers and the object."""

    def __init__(self, params: HandParams, agents: int, client: int | None = None):
        super().__init__(params.frame_seconds, client)
        self.params = params
        self.agents = agents
        self.layout = params.finger_layout(agents)
        self._urdf = hands_urdf(params, self.layout)
        self.start_q = params.start_joint_angles(agents)
        self._object_shape = pb.createCollisionShape(
            pb.GEOM_SPHERE, radius=params.object_radius * params.metres_per_px, physicsClientId=self.client
        )
        self.hands = np.zeros(0, dtype=np.int64)  # the fingers' multibody of each arena
        self.joints: list[int] = []  # joint indices, finger by finger: base, elbow
        self.distal_links: list[int] = []  # link index of each finger's fingertip

    def ensure_arenas(self, count: int) -> None:
        """Build arena slots until there are at least ``count``."""
        if count <= self.arenas:
            return
        # PyBullet loads a URDF from a file only; the file lives only while the arenas are built,
        # so a process killed at any other moment leaves nothing in /tmp
        with tempfile.TemporaryDirectory(prefix='ebts-hand-') as folder:
            urdf = Path(folder) / 'hands.urdf'
            urdf.write_text(self._urdf)
            self._build(count, str(urdf))

    def _build(self, count: int, urdf: str) -> None:
        """Arena slots up to ``count``, the fingers loaded from the URDF file ``urdf``."""
        c, p = self.client, self.params
        hands, objects = list(self.hands), list(self.objects)
        for arena in range(self.arenas, count):
            z = self.layer_z(arena)
            # self-collision on: fingertips of different fingers collide, as separate fingers would
            body = pb.loadURDF(
                urdf,
                [0, 0, z],
                IDENTITY,
                useFixedBase=True,
                flags=pb.URDF_USE_INERTIA_FROM_FILE
                | pb.URDF_USE_SELF_COLLISION
                | pb.URDF_USE_SELF_COLLISION_EXCLUDE_ALL_PARENTS,
                physicsClientId=c,
            )
            if not self.joints:
                names = {
                    pb.getJointInfo(body, j, physicsClientId=c)[1].decode(): j
                    for j in range(pb.getNumJoints(body, physicsClientId=c))
                }
                for i in range(self.agents):
                    self.joints += [names[f'finger{i}_base'], names[f'finger{i}_elbow']]
                    self.distal_links.append(names[f'finger{i}_elbow'])
            for link in range(-1, pb.getNumJoints(body, physicsClientId=c)):
                pb.changeDynamics(
                    body,
                    link,
                    linearDamping=0.0,
                    angularDamping=0.0,
                    lateralFriction=p.contact_friction,
                    restitution=0.0,
                    physicsClientId=c,
                )
            pb.changeDynamics(body, -1, activationState=pb.ACTIVATION_STATE_DISABLE_SLEEPING, physicsClientId=c)
            hands.append(body)
            obj = pb.createMultiBody(p.object_mass, self._object_shape, -1, [0, 0, z], physicsClientId=c)
            pb.changeDynamics(
                obj,
                -1,
                lateralFriction=p.contact_friction,
                spinningFriction=0.0,
                rollingFriction=0.0,
                restitution=0.0,
                linearDamping=p.object_damping,
                angularDamping=p.object_damping,
                activationState=pb.ACTIVATION_STATE_DISABLE_SLEEPING,
                physicsClientId=c,
            )
            objects.append(obj)
        self.hands = np.array(hands, dtype=np.int64)
        self.objects = np.array(objects, dtype=np.int64)

    def reset_arena(self, arena: int, object_xy: tuple[float, float]) -> None:
        """Fingers at their start pose and at rest, the object at ``object_xy`` [px]."""
        c, s = self.client, self.params.metres_per_px
        body = int(self.hands[arena])
        for joint, q in zip(self.joints, self.start_q.ravel(), strict=True):
            pb.resetJointState(body, joint, float(q), 0.0, physicsClientId=c)
        pb.setJointMotorControlArray(
            body,
            self.joints,
            pb.VELOCITY_CONTROL,
            targetVelocities=[0.0] * len(self.joints),
            forces=[self.params.joint_max_force] * len(self.joints),
            physicsClientId=c,
        )
        self.place_object(arena, (object_xy[0] * s, object_xy[1] * s))

    def urdf_text(self) -> str:
        """The fingers' URDF (metres), as loaded: what /robot_description carries."""
        return self._urdf
