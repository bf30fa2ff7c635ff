"""The compiled frame arithmetic of the collective task against a numpy model of the same formulas, bit for bit.

The numpy model below is the evaluator's former arithmetic (complex arrays,
one call per step over all arenas), with its directions and distances from
``portable_math``. numpy's complex product is the kernels' fused one
(``_times`` in ebts_ws/src/ebts_sim/kernels/frame_numerics.py) where numpy dispatches to FMA3, as on every
x86-64-v3 host: the model is a second, independent writing of the kernels'
formulas there, and not elsewhere.
"""

from __future__ import annotations

import numpy as np
import pytest
from numpy._core._multiarray_umath import __cpu_features__

from conftest import WORKSPACE
from ebts_ga.core.portable_math import hypot, unit_vectors
from ebts_ga.kernel_build import kernel_source
from ebts_sim.collective import CollectiveEvaluator
from ebts_sim.collective import evaluator as collective_evaluator
from ebts_sim.collective.frame_numerics import drive, ir_rays, sensor_bits, store_positions

KERNEL_SOURCE = WORKSPACE / 'src' / 'ebts_sim' / 'kernels' / 'frame_numerics.py'


def random_state(ev: CollectiveEvaluator, arenas: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Headings (A, k) and bodies (A, k + 2) (robots, object, goal): many of them near walls and each other."""
    rng = np.random.default_rng(seed)
    half = ev.params.field_half_size
    k = ev.agents
    heading = rng.uniform(-20.0, 20.0, (arenas, k))
    bodies = rng.uniform(-half, half, (arenas, k + 2)) + 1j * rng.uniform(-half, half, (arenas, k + 2))
    # crowd a third of the arenas around their object, where rays hit robots and the object
    crowd = (
        bodies[: arenas // 3, k : k + 1]
        + rng.normal(0, 60, (arenas // 3, k))
        + 1j * rng.normal(0, 60, (arenas // 3, k))
    )
    bodies[: arenas // 3, :k] = crowd
    return heading, bodies


def numpy_rays(ev: CollectiveEvaluator, heading: np.ndarray, bodies: np.ndarray):
    """The former numpy arithmetic of the IR rays: facing, rays' (x, y) [m] and which could hit."""
    p, k = ev.params, ev.agents
    pos = bodies[:, :k]
    facing = unit_vectors(heading)
    dirs = facing[:, :, None] * ev._ir_rotations
    radii = np.array([ev._ray_start, ev._ray_end])[:, None, None, None]
    spans = pos[:, :, None] + radii * dirs
    ends = spans * p.metres_per_px
    xy = ends.view(np.float64).reshape(2, -1, 2)
    wall = (np.maximum(np.abs(spans.real), np.abs(spans.imag)) > ev._wall_near).any(axis=0)
    seen = (bodies.T[: k + 1, :, None, None] - spans[0]) * dirs.conj()
    near = np.abs(seen.imag) < ev._body_reach[:, None, None, None]
    near &= seen.real > ev._behind_start[:, None, :, None]
    near &= seen.real < ev._beyond_tip[:, None, None, None]
    return facing, xy, (wall | near.any(axis=0)).ravel()


def numpy_bits(ev: CollectiveEvaluator, fraction: np.ndarray, facing: np.ndarray, bodies: np.ndarray):
    """The former numpy arithmetic of the sensor bits and the photo distances."""
    p, k = ev.params, ev.agents
    pos = bodies[:, :k]
    a = len(bodies)
    bits = np.empty((a, k, 5), dtype=np.uint8)
    bits[:, :, :3] = fraction <= 1.0
    d = bodies[:, k:][:, None, :] - pos[:, :, None]
    axes = facing[:, :, None] * ev._photo_rotations
    along = (d[:, :, None, :] * axes.conj()[:, :, :, None]).real
    dist = hypot(d.real, d.imag)[:, :, None, :]
    seen = (dist <= p.photo_range) & (along >= ev._photo_cos * dist)
    bits[:, :, 3:] = seen[..., 0] | seen[..., 1]
    return bits, np.where(seen, dist, np.inf).min(axis=-1)


@pytest.mark.skipif(not __cpu_features__.get('FMA3'), reason="numpy's complex product is the kernels' only with FMA3")
@pytest.mark.parametrize('agents', [1, 2, 4])
def test_rays_bits_drive_and_positions_have_the_bits_of_the_numpy_formulas(agents):
    ev = CollectiveEvaluator(agents)
    arenas = 600
    try:
        heading, bodies = random_state(ev, arenas, seed=agents)
        rays = np.zeros((2, arenas * agents * 3, 3))
        facing = np.empty((arenas, agents), dtype=np.complex128)
        cast = np.empty(arenas * agents * 3, dtype=bool)
        args = (ev._ir_rotations, ev._ray_start, ev._ray_end, ev.params.metres_per_px, ev._wall_near)
        limits = (ev._body_reach, ev._behind_start, ev._beyond_tip)
        chosen = ir_rays(heading, bodies, *args, *limits, False, rays, facing, cast)
        want_facing, want_xy, want_cast = numpy_rays(ev, heading, bodies)
        assert facing.tobytes() == want_facing.tobytes()
        assert rays[:, :, :2].tobytes() == want_xy.tobytes()
        assert np.array_equal(cast, want_cast) and chosen == want_cast.sum()
        assert 0.05 < want_cast.mean() < 0.95  # both kinds of ray are there to compare
        ir_rays(heading, bodies, *args, *limits, True, rays, facing, cast)
        assert cast.all()

        rng = np.random.default_rng(agents)
        fraction = np.where(rng.random((arenas, agents, 3)) < 0.3, rng.random((arenas, agents, 3)), 2.0)
        bits = np.empty((arenas, agents, 5), dtype=np.uint8)
        photo = np.empty((arenas, agents, 2))
        sensor_bits(
            fraction, facing, bodies, ev._photo_rotations, ev.params.photo_range, ev._photo_cos, 0.0, bits, photo
        )
        want_bits, want_photo = numpy_bits(ev, fraction, facing, bodies)
        assert np.array_equal(bits, want_bits) and photo.tobytes() == want_photo.tobytes()
        assert 0.05 < want_bits[..., 3:].mean() < 0.95

        actions = ev._motion(rng.choice(ev.params.wheel_speeds, (arenas, agents, 2)))
        vx, vy = np.empty(arenas * agents), np.empty(arenas * agents)
        turned = heading.copy()
        drive(actions, turned, vx, vy)
        velocity = (actions[..., 2] * unit_vectors(heading + actions[..., 1])).ravel()
        assert vx.tobytes() == velocity.real.tobytes() and vy.tobytes() == velocity.imag.tobytes()
        assert turned.tobytes() == (heading + actions[..., 0]).tobytes()

        xyz = rng.uniform(-4.0, 4.0, (arenas * (agents + 1), 3))
        stored = bodies.copy()
        store_positions(xyz, ev._px_per_m, stored)
        want = ((xyz[:, 0] + 1j * xyz[:, 1]) * ev._px_per_m).reshape(arenas, agents + 1)
        assert stored[:, : agents + 1].tobytes() == want.tobytes()
        assert stored[:, agents + 1].tobytes() == bodies[:, agents + 1].tobytes()  # the goal is not a body
    finally:
        ev.close()


def exported_types():
    """Each kernel's argument types as kernels/frame_numerics.py exports them (numba types)."""
    from numba.core import sigutils

    exports = kernel_source(KERNEL_SOURCE).EXPORTS
    return {name: sigutils.normalize_signature(signature)[0] for name, signature in exports.items()}


def test_the_evaluator_passes_every_kernel_the_dtypes_and_dimensions_it_was_compiled_for(monkeypatch):
    # The compiled kernels do not check their arrays: one of another dtype is read as if it had theirs.
    import numba

    wanted, calls = exported_types(), []

    def checked(name):
        kernel = getattr(collective_evaluator, name)

        def call(*args):
            for index, (arg, want) in enumerate(zip(args, wanted[name], strict=True)):
                if isinstance(want, numba.types.Array):
                    got = numba.typeof(arg)
                    assert (got.dtype, got.ndim) == (want.dtype, want.ndim), (name, index, got, want)
                else:
                    assert isinstance(arg, (bool, int, float, np.bool_, np.integer, np.floating)), (name, index, arg)
            calls.append(name)
            return kernel(*args)

        return call

    for name in wanted:
        monkeypatch.setattr(collective_evaluator, name, checked(name))
    for agents in (1, 2, 4):
        ev = CollectiveEvaluator(agents)
        genomes = [np.ones(ev.spec.genome_length, np.uint8), np.zeros(ev.spec.genome_length, np.uint8)]
        ev.evaluate_episodes(genomes, [[0, 3], [5]], record=True)
        ev.close()
    assert set(calls) == set(wanted), sorted(set(calls))
