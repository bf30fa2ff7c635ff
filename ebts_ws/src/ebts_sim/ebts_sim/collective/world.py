"""The PyBullet world of the collective task: walls, robots and object of many arenas.

See ebts_sim.layered_world for why arenas stacked in z compute identically.
Robots and the object are spheres with frictionless (normal-only) contacts,
so nothing turns; between episodes an arena is reset (poses, velocities) and
its start poses are clear of every other body, so contacts of the last
episode cannot reach into the next one.

Units: the task works in px; PyBullet in metres (``metres_per_px``).
"""

from __future__ import annotations

import numpy as np
import pybullet as pb

from ebts_ga.core.tasks.collective import CollectiveParams

from ..layered_world import IDENTITY, ZERO3, LayeredWorld

WALL_HALF_HEIGHT_M = 0.5


class ArenaWorld(LayeredWorld):
    """Collective-task arenas in one DIRECT PyBullet client."""

    def __init__(self, params: CollectiveParams, agents: int, client: int | None = None):
        super().__init__(params.frame_seconds, client)
        self.params = params
        self.agents = agents
        self.scale = params.metres_per_px
        s = self.scale
        self._robot_shape = pb.createCollisionShape(
            pb.GEOM_SPHERE, radius=params.robot_radius * s, physicsClientId=self.client
        )
        self._object_shape = pb.createCollisionShape(
            pb.GEOM_SPHERE, radius=params.object_radius * s, physicsClientId=self.client
        )
        half, t = params.field_half_size * s, params.wall_thickness * s
        long_side = [half + 2 * t, t / 2, WALL_HALF_HEIGHT_M]
        short_side = [t / 2, half + 2 * t, WALL_HALF_HEIGHT_M]
        self._wall_shape = pb.createCollisionShapeArray(
            [pb.GEOM_BOX] * 4,
            halfExtents=[long_side, long_side, short_side, short_side],
            collisionFramePositions=[
                [0, half + t / 2, 0],
                [0, -half - t / 2, 0],
                [half + t / 2, 0, 0],
                [-half - t / 2, 0, 0],
            ],
            physicsClientId=self.client,
        )
        self.robots = np.zeros((0, agents), dtype=np.int64)  # body ids (arena, agent)
        self.walls: list[int] = []

    def ensure_arenas(self, count: int) -> None:
        """Build arena slots until there are at least ``count`` (never removes any).

        One creation call per kind of body (walls, robots, objects) for all new
        arenas: a call costs far more than a body in it. So the walls' ids come
        before the robots' and the robots' before the objects', as within each
        arena when they were made arena by arena (the same physics, bit for bit).
        PyBullet's client-side body list then holds only the last body of each
        call (``getNumBodies`` undercounts); nothing here asks it, and every
        call made on these bodies goes to the physics server, which has them all.
        """
        c, p = self.client, self.params
        new = range(self.arenas, count)
        if not new:
            return
        z = [self.layer_z(arena) for arena in new]

        def create(mass: float, shape: int, copies: int) -> list[int]:
            at = [[0.0, 0.0, zi] for zi in z for _ in range(copies)]
            return list(pb.createMultiBody(mass, shape, -1, batchPositions=at, physicsClientId=c))

        walls = create(0, self._wall_shape, 1)
        robots = create(p.robot_mass, self._robot_shape, self.agents)
        objects = create(p.object_mass, self._object_shape, 1)
        # frictionless, inelastic, never asleep; only the object is damped (it slides to rest)
        for body, damping in [(b, 0.0) for b in robots] + [(b, p.object_damping) for b in objects]:
            pb.changeDynamics(
                body,
                -1,
                lateralFriction=0.0,
                spinningFriction=0.0,
                rollingFriction=0.0,
                restitution=0.0,
                linearDamping=damping,
                angularDamping=0.0,
                activationState=pb.ACTIVATION_STATE_DISABLE_SLEEPING,
                physicsClientId=c,
            )
        for body in walls:
            pb.changeDynamics(body, -1, lateralFriction=0.0, restitution=0.0, physicsClientId=c)
        self.walls += walls
        self.robots = np.concatenate([self.robots, np.array(robots, dtype=np.int64).reshape(-1, self.agents)])
        self.objects = np.concatenate([self.objects, np.array(objects, dtype=np.int64)])

    def reset_arena(self, arena: int, robot_xy: np.ndarray, object_xy: tuple[float, float]) -> None:
        """Put an arena's robots and object at these positions [px], at rest."""
        c, s, z = self.client, self.scale, self.layer_z(arena)
        for body, (x, y) in zip(self.robots[arena], robot_xy, strict=True):
            pb.resetBasePositionAndOrientation(int(body), [x * s, y * s, z], IDENTITY, physicsClientId=c)
            pb.resetBaseVelocity(int(body), ZERO3, ZERO3, physicsClientId=c)
        self.place_object(arena, (object_xy[0] * s, object_xy[1] * s))
