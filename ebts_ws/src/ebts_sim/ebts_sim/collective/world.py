"""The PyBullet world of the collective task: many arenas, one DIRECT client.

Arenas are stacked along z, one layer each, every body of an arena lying in
that layer's plane: no gravity, no ground, planar velocities only, spheres and
boxes whose contacts have frictionless (normal) impulses, so nothing ever
leaves its plane and nothing turns. Because every body of an arena shares its
z, all the arithmetic PyBullet does for an arena (contact normals, impulses,
ray hits) sees the same x, y numbers whatever layer the arena is in: an
episode computes bit-identically in any arena slot, next to any other arenas.
Other layers are out of reach (layers are far apart and rays stay in theirs).

Between episodes an arena is reset (poses, velocities); contacts of the last
episode cannot reach into the next one because every start pose is clear of
every other body. Bullet is asked for deterministic pair and manifold ordering,
and bodies never sleep, so the solver order within an arena depends on that
arena alone.

Units: the task works in px; PyBullet in metres (``metres_per_px``).
"""
from __future__ import annotations

import numpy as np
import pybullet as pb

from .params import CollectiveParams

LAYER_SPACING_M = 4.0       # vertical distance between arenas (bodies are < 0.5 m tall)
WALL_HALF_HEIGHT_M = 0.5
ZERO3 = (0.0, 0.0, 0.0)
IDENTITY = (0.0, 0.0, 0.0, 1.0)


class ArenaWorld:
    """Owns one DIRECT PyBullet client holding ``arenas`` collective arenas."""

    def __init__(self, params: CollectiveParams, agents: int):
        self.params = params
        self.agents = agents
        self.client = pb.connect(pb.DIRECT)
        self.scale = params.metres_per_px
        pb.setGravity(0, 0, 0, physicsClientId=self.client)
        pb.setPhysicsEngineParameter(fixedTimeStep=params.frame_seconds, numSubSteps=1,
                                     deterministicOverlappingPairs=1, physicsClientId=self.client)
        s = self.scale
        self._robot_shape = pb.createCollisionShape(pb.GEOM_SPHERE, radius=params.robot_radius * s,
                                                    physicsClientId=self.client)
        self._object_shape = pb.createCollisionShape(pb.GEOM_SPHERE, radius=params.object_radius * s,
                                                     physicsClientId=self.client)
        half, t = params.field_half_size * s, params.wall_thickness * s
        long_side = [half + 2 * t, t / 2, WALL_HALF_HEIGHT_M]
        short_side = [t / 2, half + 2 * t, WALL_HALF_HEIGHT_M]
        self._wall_shape = pb.createCollisionShapeArray(
            [pb.GEOM_BOX] * 4, halfExtents=[long_side, long_side, short_side, short_side],
            collisionFramePositions=[[0, half + t / 2, 0], [0, -half - t / 2, 0],
                                     [half + t / 2, 0, 0], [-half - t / 2, 0, 0]],
            physicsClientId=self.client)
        self.robots = np.zeros((0, agents), dtype=np.int64)   # body ids (arena, agent)
        self.objects = np.zeros(0, dtype=np.int64)            # body id per arena
        self.walls: list[int] = []

    @property
    def arenas(self) -> int:
        """Arena slots built so far."""
        return len(self.objects)

    def layer_z(self, arena: int) -> float:
        """z of an arena's plane [m]."""
        return arena * LAYER_SPACING_M

    def ensure_arenas(self, count: int) -> None:
        """Build arena slots until there are at least ``count`` (never removes any)."""
        c, p = self.client, self.params
        robots, objects = [list(r) for r in self.robots], list(self.objects)
        for arena in range(self.arenas, count):
            z = self.layer_z(arena)
            self.walls.append(pb.createMultiBody(0, self._wall_shape, -1, [0, 0, z], physicsClientId=c))
            row = []
            for _ in range(self.agents):
                body = pb.createMultiBody(p.robot_mass, self._robot_shape, -1, [0, 0, z], physicsClientId=c)
                row.append(body)
            robots.append(row)
            objects.append(pb.createMultiBody(p.object_mass, self._object_shape, -1, [0, 0, z],
                                              physicsClientId=c))
        for body in [b for r in robots[self.arenas:] for b in r]:
            pb.changeDynamics(body, -1, lateralFriction=0.0, spinningFriction=0.0, rollingFriction=0.0,
                              restitution=0.0, linearDamping=0.0, angularDamping=0.0,
                              activationState=pb.ACTIVATION_STATE_DISABLE_SLEEPING, physicsClientId=c)
        for body in objects[self.arenas:]:
            pb.changeDynamics(body, -1, lateralFriction=0.0, spinningFriction=0.0, rollingFriction=0.0,
                              restitution=0.0, linearDamping=p.object_damping, angularDamping=0.0,
                              activationState=pb.ACTIVATION_STATE_DISABLE_SLEEPING, physicsClientId=c)
        for body in self.walls[len(self.objects):]:
            pb.changeDynamics(body, -1, lateralFriction=0.0, restitution=0.0, physicsClientId=c)
        self.robots = np.array(robots, dtype=np.int64).reshape(-1, self.agents)
        self.objects = np.array(objects, dtype=np.int64)

    def reset_arena(self, arena: int, robot_xy: np.ndarray, object_xy: tuple[float, float]) -> None:
        """Put an arena's robots and object at these positions [px], at rest."""
        c, s, z = self.client, self.scale, self.layer_z(arena)
        for body, (x, y) in zip(self.robots[arena], robot_xy):
            pb.resetBasePositionAndOrientation(int(body), [x * s, y * s, z], IDENTITY, physicsClientId=c)
            pb.resetBaseVelocity(int(body), ZERO3, ZERO3, physicsClientId=c)
        ox, oy = object_xy
        body = int(self.objects[arena])
        pb.resetBasePositionAndOrientation(body, [ox * s, oy * s, z], IDENTITY, physicsClientId=c)
        pb.resetBaseVelocity(body, ZERO3, ZERO3, physicsClientId=c)

    def close(self) -> None:
        """Disconnect the client."""
        if self.client is not None and pb.isConnected(self.client):
            pb.disconnect(self.client)
        self.client = None

    def __del__(self):
        try:
            self.close()
        except Exception:  # interpreter shutdown: pybullet may be gone already
            pass
