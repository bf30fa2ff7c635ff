"""The least PyBullet work each task needs per frame, written independently of the evaluators.

A reference for ``bench/eval_speed.py`` that the evaluator's own call pattern
cannot flatter: a world built here, then per frame only what the task cannot
do without.

* collective: one velocity write per robot, one step for all arenas, one
  pose read per body, and one ray batch holding the three IR rays of each
  robot that a wall, another robot or the object is within reach of;
* hand: one motor write per hand, one step for all arenas, one joint-state
  read per hand, one contact query and one pose read per object.

The agents move as a random table moves them: each draws new actuator
values every ``HOLD_FRAMES`` frames (seeded), so the workload (contacts,
rays near walls) is a random table's, not an evolved one's. Only the
PyBullet calls are timed -- not building the world, not the numpy that
works out the arguments -- so this is what those calls cost, with nothing
of ours around them.
"""

from __future__ import annotations

import math
import tempfile
import time
from pathlib import Path

import numpy as np
import pybullet as pb

HOLD_FRAMES = 30  # frames an agent keeps its drawn actuator values
BASE_Z, SPACING_Z = 1024.0, 4.0  # arena planes, as the evaluators lay them out (one binade)
MARGIN_PX = 5.0


def _world(frame_seconds: float) -> int:
    c = pb.connect(pb.DIRECT)
    pb.setGravity(0, 0, 0, physicsClientId=c)
    pb.setPhysicsEngineParameter(fixedTimeStep=frame_seconds, numSubSteps=1, physicsClientId=c)
    return c


def collective_minimum(agents: int, arenas: int, params, seed: int = 0) -> tuple[float, float]:
    """(us per arena-frame, IR rays cast per arena-frame) of the collective task's least PyBullet work."""
    p = params
    s = p.metres_per_px
    c = _world(p.frame_seconds)
    half, t = p.field_half_size * s, p.wall_thickness * s
    boxes = [
        ([0, half + t / 2], [half + 2 * t, t / 2, 0.5]),
        ([0, -half - t / 2], [half + 2 * t, t / 2, 0.5]),
        ([half + t / 2, 0], [t / 2, half + 2 * t, 0.5]),
        ([-half - t / 2, 0], [t / 2, half + 2 * t, 0.5]),
    ]
    walls = pb.createCollisionShapeArray(  # one static body per arena holds its four walls
        [pb.GEOM_BOX] * 4,
        halfExtents=[e for _, e in boxes],
        collisionFramePositions=[[xy[0], xy[1], 0] for xy, _ in boxes],
        physicsClientId=c,
    )
    robot_shape = pb.createCollisionShape(pb.GEOM_SPHERE, radius=p.robot_radius * s, physicsClientId=c)
    object_shape = pb.createCollisionShape(pb.GEOM_SPHERE, radius=p.object_radius * s, physicsClientId=c)
    starts = np.array(p.start_poses(agents))
    robots, objects = [], []
    for a in range(arenas):
        z = BASE_Z + SPACING_Z * a
        pb.createMultiBody(0, walls, -1, [0, 0, z], physicsClientId=c)
        for x, y, _ in starts:
            body = pb.createMultiBody(p.robot_mass, robot_shape, -1, [x * s, y * s, z], physicsClientId=c)
            pb.changeDynamics(body, -1, lateralFriction=0, restitution=0, linearDamping=0, physicsClientId=c)
            robots.append(body)
        body = pb.createMultiBody(p.object_mass, object_shape, -1, [0, 0, z], physicsClientId=c)
        pb.changeDynamics(body, -1, lateralFriction=0, restitution=0, linearDamping=p.object_damping, physicsClientId=c)
        objects.append(body)
    heading = np.tile(starts[:, 2], arenas)  # (arenas * agents,)
    z_of_robot = np.repeat(BASE_Z + SPACING_Z * np.arange(arenas), agents)
    speeds = np.array(p.wheel_speeds, dtype=np.float64)
    angles = np.radians(np.array(p.ir_angles_deg))
    reach = p.robot_radius + p.ir_range
    rng = np.random.default_rng(seed)
    rays = 0
    elapsed = 0.0  # in PyBullet calls
    for frame in range(p.scoring.frames):
        if frame % HOLD_FRAMES == 0:
            left, right = speeds[rng.integers(0, 4, len(robots))], speeds[rng.integers(0, 4, len(robots))]
        turn = (right - left) / (2 * p.robot_radius)
        forward = (left + right) / 2 * s / p.frame_seconds
        vx, vy = forward * np.cos(heading + turn / 2), forward * np.sin(heading + turn / 2)
        velocities = list(zip(robots, vx.tolist(), vy.tolist(), strict=True))
        heading = heading + turn
        started = time.perf_counter()
        for body, x, y in velocities:
            pb.resetBaseVelocity(body, [x, y, 0], [0, 0, 0], physicsClientId=c)
        pb.stepSimulation(physicsClientId=c)
        poses = [pb.getBasePositionAndOrientation(b, physicsClientId=c)[0] for b in robots + objects]
        elapsed += time.perf_counter() - started
        xy_all = np.array(poses)[:, :2] / s
        robot_xy, object_xy = xy_all[: len(robots)], xy_all[len(robots) :]
        # who could see anything: near a wall, the object or another robot of its arena
        xy = robot_xy.reshape(arenas, agents, 2)
        near = (np.abs(xy) > p.field_half_size - reach - MARGIN_PX).any(axis=-1)
        near |= np.hypot(*(xy - object_xy[:, None, :]).transpose(2, 0, 1)) < reach + p.object_radius + MARGIN_PX
        gaps = np.hypot(*(xy[:, :, None, :] - xy[:, None, :, :]).transpose(3, 0, 1, 2))
        gaps[:, np.arange(agents), np.arange(agents)] = math.inf
        near |= (gaps < reach + p.robot_radius + MARGIN_PX).any(axis=-1)
        casting = np.flatnonzero(near.ravel())
        if casting.size:
            directions = heading[casting, None] + angles[None, :]  # (n, 3)
            unit = np.stack([np.cos(directions), np.sin(directions)], axis=-1)
            centre = robot_xy[casting, None, :]
            z = np.repeat(z_of_robot[casting], 3)[:, None]
            ray_from = np.concatenate([((centre + (p.robot_radius + 0.5) * unit) * s).reshape(-1, 2), z], axis=1)
            ray_to = np.concatenate([((centre + reach * unit) * s).reshape(-1, 2), z], axis=1)
            started = time.perf_counter()
            pb.rayTestBatch(ray_from, ray_to, numThreads=1, physicsClientId=c)
            elapsed += time.perf_counter() - started
            rays += len(ray_from)
    pb.disconnect(c)
    arena_frames = arenas * p.scoring.frames
    return elapsed / arena_frames * 1e6, rays / arena_frames


def hand_minimum(agents: int, arenas: int, params, seed: int = 0) -> tuple[float, float]:
    """(us per arena-frame, contact points read per arena-frame) of the hand task's least PyBullet work."""
    from ebts_sim.hand.world import hands_urdf  # the task's fingers, as a URDF

    p = params
    s = p.metres_per_px
    c = _world(p.frame_seconds)
    with tempfile.TemporaryDirectory() as tmp:
        urdf = Path(tmp) / 'hands.urdf'
        urdf.write_text(hands_urdf(p, p.finger_layout(agents)))
        flags = (
            pb.URDF_USE_INERTIA_FROM_FILE | pb.URDF_USE_SELF_COLLISION | pb.URDF_USE_SELF_COLLISION_EXCLUDE_ALL_PARENTS
        )
        hands = [
            pb.loadURDF(str(urdf), [0, 0, BASE_Z + SPACING_Z * a], useFixedBase=True, flags=flags, physicsClientId=c)
            for a in range(arenas)
        ]
    joints = list(range(pb.getNumJoints(hands[0], physicsClientId=c)))
    movable = [j for j in joints if pb.getJointInfo(hands[0], j, physicsClientId=c)[2] == pb.JOINT_REVOLUTE]
    start_q = np.asarray(p.start_joint_angles(agents)).ravel()
    shape = pb.createCollisionShape(pb.GEOM_SPHERE, radius=p.object_radius * s, physicsClientId=c)
    objects = []
    for a, hand in enumerate(hands):
        for j, q in zip(movable, start_q, strict=True):
            pb.resetJointState(hand, j, float(q), 0.0, physicsClientId=c)
        x, y = p.object_start(a % p.start_count)
        body = pb.createMultiBody(p.object_mass, shape, -1, [x * s, y * s, BASE_Z + SPACING_Z * a], physicsClientId=c)
        pb.changeDynamics(
            body, -1, lateralFriction=p.contact_friction, linearDamping=p.object_damping, physicsClientId=c
        )
        objects.append(body)
    forces = [p.joint_max_force] * len(movable)
    rng = np.random.default_rng(seed)
    contacts = 0
    elapsed = 0.0  # in PyBullet calls
    for frame in range(p.scoring.frames):
        if frame % HOLD_FRAMES == 0:
            rates = rng.uniform(-1.0, 1.0, (arenas, len(movable))).tolist()  # rad/s
        started = time.perf_counter()
        for hand, rate in zip(hands, rates, strict=True):
            pb.setJointMotorControlArray(
                hand, movable, pb.VELOCITY_CONTROL, targetVelocities=rate, forces=forces, physicsClientId=c
            )
        pb.stepSimulation(physicsClientId=c)
        for hand in hands:
            pb.getJointStates(hand, movable, physicsClientId=c)
        for body in objects:
            contacts += len(pb.getContactPoints(bodyA=body, physicsClientId=c))
            pb.getBasePositionAndOrientation(body, physicsClientId=c)
        elapsed += time.perf_counter() - started
    pb.disconnect(c)
    arena_frames = arenas * p.scoring.frames
    return elapsed / arena_frames * 1e6, contacts / arena_frames


MINIMUM = {'collective': collective_minimum, 'hand': hand_minimum}
