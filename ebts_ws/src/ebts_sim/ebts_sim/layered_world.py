"""What the tasks' PyBullet worlds share: one DIRECT client, arenas stacked along z.

Every body of an arena lies in that arena's plane (z = LAYER_BASE_M + arena
x LAYER_SPACING_M); there is no gravity and no ground, velocities are
planar, so nothing ever leaves its plane. An episode must compute
bit-identically in any arena slot and next to any other arenas (its start
poses touch nothing): the evaluation skipping, and "same result whatever
the workers", rest on it. It never runs after other episodes in the same
world: the evaluator makes a new world for every chunk (ebts_sim.batch_evaluator).
Bullet's arithmetic does not see x and y alone, though: some of it rounds
sums with z. Those roundings are the same in every plane only if every z
lies in one binade (one power of two up to the next, where doubles have one
spacing), hence the base of 1,024 m and at most 256 planes 4 m apart. With
planes at z = 0, 4, 8, ... the fitness of a 4-robot table differed in its
last bits between slots 0, 1, 2-3 and 4 onwards (7 of 30 genomes of a
generation); with one binade, none do. Bullet is asked for deterministic
pair ordering; bodies never sleep.

Every contact island is iterated to the end (``solverResidualThreshold`` 0:
each island's solve stops after ``numSolverIterations``, 50, or once an
iteration changes nothing at all). With Bullet's default threshold (1e-7)
an island stops as soon as its residual falls below it, and the arenas
beside an episode changed where that happened: an evolved 4-robot table of
a paper run got E1 2.7091514712159053 in one 40-arena batch and
2.7091514783368544 alone (docs/determinism.md, 2026-12-23;
tests/ebts_sim/test_batch_and_history.py). It costs about a tenth more
time per evaluation (collective) and a sixth (hand).
"""

from __future__ import annotations

import numpy as np
import pybullet as pb

LAYER_SPACING_M = 4.0  # vertical distance between arenas (bodies are < 1 m tall)
LAYER_BASE_M = 1024.0  # z of arena 0: every plane in [1024, 2048), one binade (see above)
MAX_ARENAS = 256  # planes that fit in that binade
IDENTITY = (0.0, 0.0, 0.0, 1.0)
ZERO3 = (0.0, 0.0, 0.0)


class LayeredWorld:
    """Owns one DIRECT PyBullet client; subclasses add their arenas' bodies."""

    def __init__(self, frame_seconds: float, client: int | None = None):
        """A new, empty world: in a new client, or in ``client`` (one handed over), emptied by a reset."""
        if client is None:
            self.client = pb.connect(pb.DIRECT)
            # The DIRECT client's built-in TinyRenderer builds a render mesh of every body made (a sphere took
            # ~240 us, 35x the rest of its creation). Nothing here renders through PyBullet (pictures are drawn
            # from the poses), so it goes; loadPlugin of a loaded plugin's name gives its id.
            pb.unloadPlugin(
                pb.loadPlugin('tinyRendererPlugin', physicsClientId=self.client), physicsClientId=self.client
            )
        else:
            self.client = client
            pb.resetSimulation(physicsClientId=client)  # a new Bullet world: no body, pair or manifold is left
        pb.setGravity(0, 0, 0, physicsClientId=self.client)
        pb.setPhysicsEngineParameter(
            fixedTimeStep=frame_seconds,
            numSubSteps=1,
            deterministicOverlappingPairs=1,
            solverResidualThreshold=0.0,
            physicsClientId=self.client,
        )
        self.objects = np.zeros(0, dtype=np.int64)  # the transported object of each arena

    @property
    def arenas(self) -> int:
        """Arena slots built so far."""
        return len(self.objects)

    @staticmethod
    def layer_z(arena: int) -> float:
        """Z of an arena's plane [m]."""
        if not 0 <= arena < MAX_ARENAS:
            raise ValueError(f'arena {arena} is outside 0..{MAX_ARENAS - 1} (planes must share one binade)')
        return LAYER_BASE_M + arena * LAYER_SPACING_M

    def place_object(self, arena: int, xy_m: tuple[float, float]) -> None:
        """Put an arena's object at (x, y) [m] in its plane, at rest."""
        body = int(self.objects[arena])
        pb.resetBasePositionAndOrientation(
            body, [xy_m[0], xy_m[1], self.layer_z(arena)], IDENTITY, physicsClientId=self.client
        )
        pb.resetBaseVelocity(body, ZERO3, ZERO3, physicsClientId=self.client)

    def hand_over(self) -> int:
        """Give up this world's client to a new world (cheaper than a new connection) and release the rest."""
        client = self.client
        if client is None:
            raise RuntimeError('this world has no client left')
        self.client = None
        self.close()
        return client

    def close(self) -> None:
        """Disconnect the client."""
        if self.client is not None and pb.isConnected(self.client):
            pb.disconnect(self.client)
        self.client = None

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:  # interpreter shutdown: pybullet may be gone already
            pass
