"""The collective task's per-frame arithmetic: the rays to cast, the sensor bits, the drive.

The source of the compiled module ``ebts_sim.collective.frame_numerics``:
setup.py has numba compile the kernels of ``EXPORTS`` ahead of time
(:mod:`ebts_ga.kernel_build`), so that no process imports numba at run time.

Why compiled: a frame of a batch did about 65 numpy calls on arrays of a
few hundred numbers, and each costs microseconds whatever its size. A worker
that simulates half of a generation pays that fixed work as often as one
process that simulates all of it, so it bounded how far two workers could
get from twice one process (docs/performance-log.md, 2026-12-21). Here each step is one call
whose cost grows with the robots alone.

Every number comes from one fixed formula, so that it has the same bits on
every x86-64 host whatever its SIMD level (docs/determinism.md): a
direction ``exp(1j h)`` is ``portable_math.sin_cos(h)``, never libm's sin
and cos (glibc picks an FMA build of them by the CPU); a product of complex
numbers a b is ``(fma(ar, br, -(ai bi)), fma(ar, bi, ai br))``
(:func:`_times`; a fused multiply-add is exactly rounded wherever it runs,
in hardware or not); a distance is ``portable_math.hypot_scalar``. numba
compiles without fast-math, so nothing else is fused or reordered; the
compiled module holds baseline x86-64 code, the same on every host.

Positions are complex numbers x + iy [px], as in the evaluator.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import cast

import numpy as np
from llvmlite import ir  # type: ignore[import-untyped]
from numba import njit, types
from numba.extending import intrinsic

from ebts_ga.core import portable_math


@intrinsic
def _llvm_fma(typingctx, a, b, c):  # type: ignore[no-untyped-def]
    """The fused multiply-add a b + c, rounded once (llvm.fma: exact on every host, in hardware or not)."""

    def codegen(context, builder, signature, args):  # type: ignore[no-untyped-def]
        double = ir.DoubleType()
        fma = builder.module.declare_intrinsic('llvm.fma', [double], ir.FunctionType(double, [double] * 3))
        return builder.call(fma, args)

    return types.float64(types.float64, types.float64, types.float64), codegen


# what setup.py compiles, with the types the evaluator passes (arrays of any layout); the compiled module does
# not check an array's dtype or dimensions, so every caller must pass exactly these
EXPORTS = {
    'ir_rays': 'i8(f8[:,:], c16[:,:], c16[:], f8, f8, f8, f8, f8[:], f8[:,:], f8[:], b1, f8[:,:,:], c16[:,:], b1[:])',
    'sensor_bits': 'void(f8[:, :, :], c16[:, :], c16[:, :], c16[:], f8, f8, f8, u1[:, :, :], f8[:, :, :])',
    'block_robots': 'void(c16[:, :], f8[:], f8[:], f8, f8, b1, b1[:, :])',
    'robots_touch': 'void(c16[:, :], i8, f8, b1[:])',
    'drive': 'void(f8[:, :, :], f8[:, :], f8[:], f8[:])',
    'store_positions': 'void(f8[:, :], f8, c16[:, :])',
}


_fma = cast(Callable[[float, float, float], float], _llvm_fma)  # how compiled code calls it
sin_cos = njit(inline='always')(portable_math.sin_cos)
hypot_scalar = njit(inline='always')(portable_math.hypot_scalar)


@njit(inline='always')
def _times(ar: float, ai: float, br: float, bi: float) -> tuple[float, float]:
    """(ar + i ai)(br + i bi), each part with one rounding of a fused multiply-add."""
    return _fma(ar, br, -(ai * bi)), _fma(ar, bi, ai * br)


@njit(nogil=True)
def ir_rays(
    heading: np.ndarray,
    bodies: np.ndarray,
    ir_rotations: np.ndarray,
    ray_start: float,
    ray_end: float,
    metres_per_px: float,
    wall_near: float,
    body_reach: np.ndarray,
    behind_start: np.ndarray,
    beyond_tip: np.ndarray,
    cast_every_ray: bool,
    rays: np.ndarray,
    facing: np.ndarray,
    cast: np.ndarray,
) -> int:
    """Every IR ray's start and end, and whether it could hit anything; returns how many could.

    ``heading`` (A, k) [rad]; ``bodies`` (A, >= k + 1) complex: the robots,
    then the object. Writes ``facing`` (A, k), each robot's unit direction;
    ``rays`` (2, A k r, >= 2), the (x, y) [m] of each ray's start and end, in
    (arena, robot, ray) order; and ``cast`` (A k r,): the rays that could hit
    a wall or a sphere (all of them with ``cast_every_ray``). A ray ``ray_start``
    to ``ray_end`` px from its robot's centre can hit a wall only if one of
    its ends is beyond ``wall_near`` in x or y, and a body b only if its
    centre lies within ``body_reach[b]`` of the ray's line, more than
    ``behind_start[b, robot]`` and less than ``beyond_tip[b]`` along it from
    the start. Each limit allows a margin beyond Bullet's own, so the rule is
    conservative; a ray is a pure query, each one on its own, so leaving out
    rays that cannot hit changes no bit of the others.
    """
    arenas, k = heading.shape
    per_robot = ir_rotations.shape[0]
    chosen = 0
    for a in range(arenas):
        for i in range(k):
            fi, fr = sin_cos(heading[a, i])
            facing[a, i] = complex(fr, fi)
            pr = bodies[a, i].real
            pi = bodies[a, i].imag
            for j in range(per_robot):
                dr, di = _times(fr, fi, ir_rotations[j].real, ir_rotations[j].imag)
                sr, si = _times(ray_start, 0.0, dr, di)
                sr, si = pr + sr, pi + si
                er, ei = _times(ray_end, 0.0, dr, di)
                er, ei = pr + er, pi + ei
                n = (a * k + i) * per_robot + j
                rays[0, n, 0], rays[0, n, 1] = _times(sr, si, metres_per_px, 0.0)
                rays[1, n, 0], rays[1, n, 1] = _times(er, ei, metres_per_px, 0.0)
                hit = cast_every_ray or max(abs(sr), abs(si)) > wall_near or max(abs(er), abs(ei)) > wall_near
                b = 0
                while not hit and b <= k:
                    # the body seen from the ray's start, turned into the ray's frame: times conj(direction)
                    along, across = _times(bodies[a, b].real - sr, bodies[a, b].imag - si, dr, -di)
                    hit = abs(across) < body_reach[b] and behind_start[b, i] < along < beyond_tip[b]
                    b += 1
                cast[n] = hit
                chosen += hit
    return chosen


@njit(nogil=True)
def sensor_bits(
    fraction: np.ndarray,
    facing: np.ndarray,
    bodies: np.ndarray,
    photo_rotations: np.ndarray,
    photo_range: float,
    photo_cos: float,
    occluder_radius: float,
    bits: np.ndarray,
    photo_distance: np.ndarray,
) -> None:
    """Each robot's sensor bits (A, k, r + s) uint8: its IR rays' hits, then its photo sensors.

    ``fraction`` (A, k, r): each IR ray's hit fraction (above 1: no hit).
    ``bodies`` (A, k + 2) complex: the robots, the object, the goal. A photo
    sensor (axis: ``facing`` turned by its rotation) sees a light source, the
    object or the goal, that lies within ``photo_range`` and at most the
    angle whose cosine is ``photo_cos`` off its axis, and, when
    ``occluder_radius`` > 0, that no other robot hides: none of their disks
    of that radius crosses the line from the sensor's robot to the source.
    Writes ``photo_distance`` (A, k, s), the nearest source each sensor sees
    [px] (inf: none).
    """
    arenas, k, per_robot = fraction.shape
    sensors = photo_rotations.shape[0]
    for a in range(arenas):
        for i in range(k):
            for j in range(per_robot):
                bits[a, i, j] = fraction[a, i, j] <= 1.0
            fr = facing[a, i].real
            fi = facing[a, i].imag
            pr = bodies[a, i].real
            pi = bodies[a, i].imag
            for s in range(sensors):
                ar, ai = _times(fr, fi, photo_rotations[s].real, photo_rotations[s].imag)
                seen = False
                nearest = math.inf
                for source in (k, k + 1):
                    dr = bodies[a, source].real - pr
                    di = bodies[a, source].imag - pi
                    distance = hypot_scalar(dr, di)
                    along = _times(dr, di, ar, -ai)[0]  # the source along the axis: d times conj(axis)
                    if distance <= photo_range and along >= photo_cos * distance:
                        if occluder_radius > 0.0 and _hidden(bodies, a, i, k, dr, di, occluder_radius):
                            continue
                        seen = True
                        nearest = min(nearest, distance)
                bits[a, i, per_robot + s] = seen
                photo_distance[a, i, s] = nearest


@njit(inline='always')
def _hidden(bodies: np.ndarray, a: int, i: int, k: int, dr: float, di: float, radius: float) -> bool:
    """Whether a robot of arena ``a`` other than ``i`` lies across the line from robot i to i + (dr, di)."""
    length2 = dr * dr + di * di
    for j in range(k):
        if j == i:
            continue
        rr = bodies[a, j].real - bodies[a, i].real
        ri = bodies[a, j].imag - bodies[a, i].imag
        along = rr * dr + ri * di  # |line| times how far along it robot j's centre is
        across = dr * ri - di * rr  # |line| times how far from it
        if 0.0 < along < length2 and across * across < radius * radius * length2:
            return True
    return False


@njit(inline='always')
def _sweep(gr: float, gi: float, dr: float, di: float, contact: float) -> float:
    """How much (0..1) of the move (dr, di) a robot can make from (gr, gi) off another before they touch.

    (gr, gi): the robot's centre minus the other's. A move that does not bring
    the centres closer is free; one that does stops where they are ``contact``
    apart (at once, if they already are or overlap).
    """
    closing = gr * dr + gi * di
    if closing >= 0.0:
        return 1.0
    gap2 = gr * gr + gi * gi
    reach2 = contact * contact
    if gap2 <= reach2:
        return 0.0
    move2 = dr * dr + di * di
    discriminant = closing * closing - move2 * (gap2 - reach2)
    if discriminant <= 0.0:
        return 1.0
    return min(1.0, (-closing - math.sqrt(discriminant)) / move2)


@njit(inline='always')
def _meet(
    bodies: np.ndarray,
    vx: np.ndarray,
    vy: np.ndarray,
    scale: float,
    contact: float,
    share: np.ndarray,
    a: int,
    i: int,
    j: int,
) -> bool:
    """Whether robots i and j of arena ``a``, each making its ``share`` of its move, end closer than they may.

    They may end no closer than ``contact``, or than they are now if that is
    closer (overlap that the physics made); ``scale``: px moved per m/s.
    """
    k = share.shape[0]
    g = bodies[a, i] - bodies[a, j]
    end_r = g.real + (vx[a * k + i] * share[i] - vx[a * k + j] * share[j]) * scale
    end_i = g.imag + (vy[a * k + i] * share[i] - vy[a * k + j] * share[j]) * scale
    limit = min(contact * contact, g.real * g.real + g.imag * g.imag)
    return end_r * end_r + end_i * end_i < limit * (1.0 - 1e-9)


@njit(nogil=True)
def block_robots(
    bodies: np.ndarray,
    vx: np.ndarray,
    vy: np.ndarray,
    px_per_velocity: float,
    contact: float,
    apply: bool,
    blocked: np.ndarray,
) -> None:
    """Cut each robot's move of this frame where it would run into another robot (``robot_contact`` block).

    ``bodies`` (A, >= k) complex: the robots' centres now [px]; ``vx``, ``vy``
    (A k,) [m/s]: their velocities for the frame, which move a robot
    ``px_per_velocity`` times as many px. First each robot keeps the largest
    share of its move that never brings it closer than ``contact`` to another
    robot where that one is now (:func:`_sweep`): a robot never moves into a
    robot that stays. Then two robots whose moves still meet (both move into
    the same place) both make the same, smaller share of their moves, up to
    where they touch, again until no two meet (after ``k`` rounds, those that
    still meet stay). Every share is decided from the shares of the round
    before, so the result does not depend on the robots' order, and every
    robot ends on its own path at a place no other robot's path reaches: no
    robot moves another, and none overlap by their moves. Writes ``blocked``
    (A, k): whether another robot cut the robot's move; with ``apply`` the
    velocities are scaled in place (those of uncut moves keep their bits),
    without it they are left alone (``robot_contact`` shove, which only counts
    the robots that another was in the way of).
    """
    arenas, k = blocked.shape
    share = np.empty(k)  # each robot's share of its move
    cut = np.empty(k)
    for a in range(arenas):
        for i in range(k):
            n = a * k + i
            dr, di = vx[n] * px_per_velocity, vy[n] * px_per_velocity
            s = 1.0
            if dr != 0.0 or di != 0.0:
                for j in range(k):
                    if j != i:
                        g = bodies[a, i] - bodies[a, j]
                        s = min(s, _sweep(g.real, g.imag, dr, di, contact))
            share[i] = s
        for rounds in range(k + 1):
            met = False
            for i in range(k):
                cut[i] = share[i]
            for i in range(k):
                for j in range(i + 1, k):
                    if (
                        share[i] == 0.0
                        and share[j] == 0.0
                        or not _meet(bodies, vx, vy, px_per_velocity, contact, share, a, i, j)
                    ):
                        continue
                    met = True
                    if rounds == k:  # still meeting after k rounds: both stay
                        cut[i] = cut[j] = 0.0
                        continue
                    g = bodies[a, i] - bodies[a, j]
                    mr = (vx[a * k + i] - vx[a * k + j]) * px_per_velocity
                    mi = (vy[a * k + i] - vy[a * k + j]) * px_per_velocity
                    both = min(share[i], share[j], _sweep(g.real, g.imag, mr, mi, contact))
                    cut[i] = min(cut[i], both)
                    cut[j] = min(cut[j], both)
            for i in range(k):
                share[i] = cut[i]
            if not met:
                break
        for i in range(k):
            blocked[a, i] = share[i] < 1.0
            if apply and share[i] != 1.0:
                vx[a * k + i] *= share[i]
                vy[a * k + i] *= share[i]


@njit(nogil=True)
def robots_touch(bodies: np.ndarray, k: int, reach: float, touch: np.ndarray) -> None:
    """Whether two robots of each arena have their centres at most ``reach`` apart: ``touch`` (A,)."""
    for a in range(bodies.shape[0]):
        touch[a] = False
        for i in range(k):
            for j in range(i + 1, k):
                g = bodies[a, i] - bodies[a, j]
                if g.real * g.real + g.imag * g.imag <= reach * reach:
                    touch[a] = True


@njit(nogil=True)
def drive(actions: np.ndarray, heading: np.ndarray, vx: np.ndarray, vy: np.ndarray) -> None:
    """Each robot's velocity for this frame (vx, vy: (A k,) [m/s]), then its heading after it.

    ``actions`` (A, k, 3): the turn [rad], half of it, and the speed [m/s] of
    each robot's row. A robot moves along the mean of its heading before and
    after the turn, and turns by all of it.
    """
    arenas, k = heading.shape
    for a in range(arenas):
        for i in range(k):
            si, co = sin_cos(heading[a, i] + actions[a, i, 1])
            vx[a * k + i], vy[a * k + i] = _times(actions[a, i, 2], 0.0, co, si)
            heading[a, i] += actions[a, i, 0]


@njit(nogil=True)
def store_positions(xyz: np.ndarray, px_per_m: float, bodies: np.ndarray) -> None:
    """The bodies' positions read back (xyz: (A (k + 1), 3) [m]) into ``bodies`` (A, >= k + 1) [px], in order."""
    arenas = bodies.shape[0]
    per_arena = xyz.shape[0] // arenas
    for a in range(arenas):
        for b in range(per_arena):
            n = a * per_arena + b
            # (x + 1j y) * px_per_m, as complex products
            yr, yi = _times(0.0, 1.0, xyz[n, 1], 0.0)
            bodies[a, b] = complex(*_times(xyz[n, 0] + yr, 0.0 + yi, px_per_m, 0.0))
