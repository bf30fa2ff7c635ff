#!/usr/bin/env python3
"""Benchmark: evaluation speed of a task against two PyBullet floors and a naive loop.

Measured in one run, in interleaved rounds (every round printed, medians
reported), in microseconds per arena-frame:

* evaluator: the task's batched evaluator on ``--genomes`` random genomes x all
  episodes (arenas side by side in one world);
* replayed calls: only the PyBullet calls the same evaluation made, replayed
  in the evaluator's own world -- its step, pose reads, velocity or motor
  writes and sensor queries -- nothing else. It shows the evaluator's own
  overhead, but not a wasteful call pattern;
* minimum: the least PyBullet work the task needs, written independently
  (bench/pybullet_floor.py): one step for all arenas, one ray batch for the
  robots that something is within reach of, one pose read per body (hand:
  one motor write, joint read and contact query per arena);
* naive: a straightforward loop, one episode at a time in a world of its own,
  one ray call per sensor, per-agent table lookups and Python arithmetic;
  also timed over its frames alone, without building its worlds.

Usage: bench/eval_speed.py --task collective --agents 2 [--genomes 10] [--rounds 3]
The last line of output is one JSON object with keys us_per_arena_frame,
floor_us_per_arena_frame (replayed calls), minimum_us_per_arena_frame,
naive_us_per_arena_frame, naive_frames_us_per_arena_frame (medians) and
rounds; a copy goes to bench/results/eval_speed_<task>_<agents>.json.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import pybullet as pb

from as_workers import run_as_workers
from bench_results import write_result
from ebts_ga.core import BehaviorTable
from ebts_sim.evaluators import make_evaluator
from pybullet_floor import MINIMUM


def evaluator_us(evaluator, genomes: np.ndarray) -> float:
    """One timed evaluation of the batch, per arena-frame."""
    arenas = len(genomes) * evaluator.episodes_per_evaluation
    start = time.perf_counter()
    evaluator.evaluate(genomes)
    return (time.perf_counter() - start) / (evaluator.scoring.frames * arenas) * 1e6


class _CallRecorder:
    """Stands in for the pybullet module inside an evaluator module and logs every call."""

    def __init__(self, real):
        self._real = real
        self.calls: list[tuple] = []

    def __getattr__(self, name):
        target = getattr(self._real, name)
        if not callable(target):
            return target

        def record(*args, **kwargs):
            # copy arrays: the evaluator refills its ray buffers in place every frame
            frozen = tuple(a.copy() if isinstance(a, np.ndarray) else a for a in args)
            self.calls.append((target, frozen, kwargs))
            return target(*args, **kwargs)

        return record


def record_calls(evaluator, genomes: np.ndarray) -> list[tuple]:
    """The PyBullet calls one evaluation of ``genomes`` makes from the evaluator's module."""
    module = sys.modules[type(evaluator).__module__]
    recorder = _CallRecorder(module.pb)
    module.pb = recorder
    try:
        evaluator.evaluate(genomes)
    finally:
        module.pb = recorder._real
    return recorder.calls


def floor_us(evaluator, genomes: np.ndarray, calls: list[tuple]) -> float:
    """Replay exactly the PyBullet calls one evaluation makes per frame, and nothing else.

    ``calls`` were recorded during an evaluation of ``genomes`` (the evaluator
    module's ``pb`` replaced by a recorder); the arenas are reset to the same
    start and the calls (rays, velocity or motor writes, steps, pose, joint
    and contact reads) replayed from a flat list. Same calls, same arguments,
    same physics: what the evaluator adds on top of this is its own cost.
    """
    episodes = [e for _ in range(len(genomes)) for e in range(evaluator.episodes_per_evaluation)]
    evaluator._active = len(episodes)
    evaluator._begin(episodes)
    start = time.perf_counter()
    for fn, args, kwargs in calls:
        fn(*args, **kwargs)
    return (time.perf_counter() - start) / (evaluator.scoring.frames * len(episodes)) * 1e6


def collective_naive_us(agents: int, genomes: np.ndarray, params, spec) -> tuple[float, float]:
    """One episode at a time, one world per episode, per-ray and per-agent Python.

    Returns (us per arena-frame, the same for the frames alone, without building the worlds).
    """
    p = params
    s = p.metres_per_px
    start = time.perf_counter()
    arena_frames = 0
    looping = 0.0  # the frames alone, without building the worlds
    for genome in genomes:
        table = BehaviorTable(spec, genome)
        for episode in range(p.goal_count):
            c = pb.connect(pb.DIRECT)
            pb.setGravity(0, 0, 0, physicsClientId=c)
            pb.setTimeStep(p.frame_seconds, physicsClientId=c)
            half, t = p.field_half_size * s, p.wall_thickness * s
            for pos, ext in (
                ([0, half + t / 2, 0], [half + 2 * t, t / 2, 0.5]),
                ([0, -half - t / 2, 0], [half + 2 * t, t / 2, 0.5]),
                ([half + t / 2, 0, 0], [t / 2, half + 2 * t, 0.5]),
                ([-half - t / 2, 0, 0], [t / 2, half + 2 * t, 0.5]),
            ):
                shape = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=ext, physicsClientId=c)
                pb.createMultiBody(0, shape, -1, pos, physicsClientId=c)
            robot_shape = pb.createCollisionShape(pb.GEOM_SPHERE, radius=p.robot_radius * s, physicsClientId=c)
            robots, headings = [], []
            for x, y, h in p.start_poses(agents):
                body = pb.createMultiBody(p.robot_mass, robot_shape, -1, [x * s, y * s, 0], physicsClientId=c)
                pb.changeDynamics(body, -1, lateralFriction=0, linearDamping=0, physicsClientId=c)
                robots.append(body)
                headings.append(h)
            obj_shape = pb.createCollisionShape(pb.GEOM_SPHERE, radius=p.object_radius * s, physicsClientId=c)
            obj = pb.createMultiBody(p.object_mass, obj_shape, -1, [0, 0, 0], physicsClientId=c)
            pb.changeDynamics(obj, -1, lateralFriction=0, linearDamping=p.object_damping, physicsClientId=c)
            goal = p.goal(episode)
            frames_started = time.perf_counter()
            for _ in range(p.scoring.frames):
                ox, oy, _ = pb.getBasePositionAndOrientation(obj, physicsClientId=c)[0]
                for i, body in enumerate(robots):
                    x, y, _ = pb.getBasePositionAndOrientation(body, physicsClientId=c)[0]
                    h = headings[i]
                    bits = []
                    for a in p.ir_angles_deg:
                        d = (math.cos(h + math.radians(a)), math.sin(h + math.radians(a)))
                        r0, r1 = p.robot_radius * s + 0.005, (p.robot_radius + p.ir_range) * s
                        hit = pb.rayTest(
                            [x + d[0] * r0, y + d[1] * r0, 0], [x + d[0] * r1, y + d[1] * r1, 0], physicsClientId=c
                        )[0]
                        bits.append(1 if hit[0] >= 0 else 0)
                    for axis in p.photo_axes_deg:
                        seen = 0
                        for sx, sy in ((ox / s, oy / s), goal):
                            dx, dy = sx - x / s, sy - y / s
                            dist = math.hypot(dx, dy)
                            ang = math.atan2(dy, dx) - (h + math.radians(axis))
                            ang = (ang + math.pi) % (2 * math.pi) - math.pi
                            if dist <= p.photo_range and abs(math.degrees(ang)) <= p.photo_half_width_deg:
                                seen = 1
                        bits.append(seen)
                    _, act = table.lookup_one(bits)
                    vl = p.wheel_speeds[act[0] * 2 + act[1]]
                    vr = p.wheel_speeds[act[2] * 2 + act[3]]
                    v, w = (vl + vr) / 2, (vr - vl) / (2 * p.robot_radius)
                    k = s / p.frame_seconds
                    pb.resetBaseVelocity(
                        body,
                        [v * math.cos(h + w / 2) * k, v * math.sin(h + w / 2) * k, 0],
                        [0, 0, 0],
                        physicsClientId=c,
                    )
                    headings[i] = h + w
                pb.stepSimulation(physicsClientId=c)
                arena_frames += 1
            looping += time.perf_counter() - frames_started
            pb.disconnect(c)
    return (time.perf_counter() - start) / arena_frames * 1e6, looping / arena_frames * 1e6


def hand_naive_us(agents: int, genomes: np.ndarray, params, spec) -> tuple[float, float]:
    """One episode at a time, one world per episode, per-finger calls and Python arithmetic.

    Returns (us per arena-frame, the same for the frames alone, without building the worlds).
    """
    import tempfile

    from ebts_ga.core.tasks.finger_kinematics import inverse
    from ebts_sim.hand.world import hands_urdf

    p = params
    s = p.metres_per_px
    l1, l2 = p.link_lengths
    layout = p.finger_layout(agents)
    tmp = tempfile.TemporaryDirectory()
    urdfs = []
    for i, finger in enumerate(layout):  # one body per finger: the straightforward build
        path = Path(tmp.name) / f'f{i}.urdf'
        path.write_text(hands_urdf(p, [finger]))
        urdfs.append(str(path))
    lo1, hi1 = (math.radians(a) for a in p.base_joint_limits_deg)
    start = time.perf_counter()
    arena_frames = 0
    looping = 0.0
    for genome in genomes:
        table = BehaviorTable(spec, genome)
        for episode in range(p.start_count):
            c = pb.connect(pb.DIRECT)
            pb.setGravity(0, 0, 0, physicsClientId=c)
            pb.setTimeStep(p.frame_seconds, physicsClientId=c)
            fingers = []
            for (base, mount, tip, elbow), urdf in zip(layout, urdfs, strict=True):
                body = pb.loadURDF(urdf, [0, 0, 0], useFixedBase=True, physicsClientId=c)
                q = inverse(np.array(base), mount, l1, l2, np.array(tip), elbow)
                for j in (0, 1):
                    pb.resetJointState(body, j, float(q[j]), physicsClientId=c)
                    pb.changeDynamics(
                        body,
                        j,
                        lateralFriction=p.contact_friction,
                        linearDamping=0,
                        angularDamping=0,
                        physicsClientId=c,
                    )
                lo2, hi2 = sorted(elbow * np.radians(p.elbow_limits_deg))
                fingers.append((body, mount, lo2, hi2))
            shape = pb.createCollisionShape(pb.GEOM_SPHERE, radius=p.object_radius * s, physicsClientId=c)
            ox, oy = p.object_start(episode)
            obj = pb.createMultiBody(p.object_mass, shape, -1, [ox * s, oy * s, 0], physicsClientId=c)
            pb.changeDynamics(
                obj, -1, lateralFriction=p.contact_friction, linearDamping=p.object_damping, physicsClientId=c
            )
            frames_started = time.perf_counter()
            for _ in range(p.scoring.frames):
                for body, mount, lo2, hi2 in fingers:
                    q1, q2 = (st[0] for st in pb.getJointStates(body, [0, 1], physicsClientId=c))
                    a2 = mount + q1 + q2
                    bits = []
                    forces = [0.0, 0.0, 0.0]
                    for pt in pb.getContactPoints(bodyA=obj, bodyB=body, physicsClientId=c):
                        rel = math.atan2(pt[7][1], pt[7][0]) - a2
                        for j, angle in enumerate(p.element_angles_deg):
                            gap = abs((rel - math.radians(angle) + math.pi) % (2 * math.pi) - math.pi)
                            if gap <= math.radians(p.element_half_width_deg):
                                forces[j] += pt[9]
                    for f in forces:
                        grade = sum(f >= t for t in p.force_thresholds)
                        bits += [grade >> 1, grade & 1]
                    _, act = table.lookup_one(bits)
                    speed = p.fingertip_speed if act[0] else 0.0
                    angle = math.radians(45 * (int(act[1]) * 4 + int(act[2]) * 2 + int(act[3])))
                    vx, vy = speed * math.cos(angle), speed * math.sin(angle)
                    a1 = mount + q1
                    jac = np.array(
                        [
                            [-l1 * math.sin(a1) - l2 * math.sin(a2), -l2 * math.sin(a2)],
                            [l1 * math.cos(a1) + l2 * math.cos(a2), l2 * math.cos(a2)],
                        ]
                    )
                    qd = jac.T @ np.linalg.solve(jac @ jac.T + p.dls_damping**2 * np.eye(2), [vx, vy])
                    qd1 = min(max(q1 + qd[0], lo1), hi1) - q1
                    qd2 = min(max(q2 + qd[1], lo2), hi2) - q2
                    pb.setJointMotorControlArray(
                        body,
                        [0, 1],
                        pb.VELOCITY_CONTROL,
                        targetVelocities=[qd1 / p.frame_seconds, qd2 / p.frame_seconds],
                        forces=[p.joint_max_force] * 2,
                        physicsClientId=c,
                    )
                pb.stepSimulation(physicsClientId=c)
                pb.getBasePositionAndOrientation(obj, physicsClientId=c)
                arena_frames += 1
            looping += time.perf_counter() - frames_started
            pb.disconnect(c)
    tmp.cleanup()
    return (time.perf_counter() - start) / arena_frames * 1e6, looping / arena_frames * 1e6


NAIVE_LOOPS = {'collective': collective_naive_us, 'hand': hand_naive_us}


def main() -> None:
    run_as_workers()
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--task', default='collective', choices=('collective', 'hand'))
    parser.add_argument('--agents', type=int, default=2)
    parser.add_argument('--genomes', type=int, default=10, help='genomes per batch (arenas = genomes x 8)')
    parser.add_argument('--rounds', type=int, default=3, help='interleaved rounds; medians count, every one printed')
    parser.add_argument('--naive-genomes', type=int, default=1)
    args = parser.parse_args()
    evaluator = make_evaluator(args.task, args.agents)
    rng = np.random.default_rng(0)
    genomes = rng.integers(0, 2, (args.genomes, evaluator.spec.genome_length), dtype=np.uint8)
    arenas = args.genomes * evaluator.episodes_per_evaluation
    frames = evaluator.scoring.frames
    naive_loop, minimum = NAIVE_LOOPS[args.task], MINIMUM[args.task]
    calls = record_calls(evaluator, genomes)
    names = ('evaluator', 'replayed', 'minimum', 'naive', 'naive_frames')
    rounds: dict[str, list[float]] = {name: [] for name in names}
    print(f'{args.task}, {args.agents} agents, {arenas} arenas x {frames} frames, us per arena-frame:')
    for r in range(args.rounds):  # interleaved: a shared machine's noise hits them alike
        rounds['evaluator'].append(evaluator_us(evaluator, genomes))
        rounds['replayed'].append(floor_us(evaluator, genomes, calls))
        least, per_frame = minimum(args.agents, arenas, evaluator.params, seed=r)
        rounds['minimum'].append(least)
        naive, naive_frames = naive_loop(args.agents, genomes[: args.naive_genomes], evaluator.params, evaluator.spec)
        rounds['naive'].append(naive)
        rounds['naive_frames'].append(naive_frames)
        unit = 'rays' if args.task == 'collective' else 'contact points'
        print(
            f'  round {r + 1}: evaluator {rounds["evaluator"][-1]:.2f}, replayed calls {rounds["replayed"][-1]:.2f}, '
            f'minimum {least:.2f} ({per_frame:.2f} {unit} per arena-frame), naive {naive:.2f} '
            f'(frames alone {naive_frames:.2f})',
            flush=True,
        )
    median = {name: statistics.median(values) for name, values in rounds.items()}
    ours = median['evaluator']
    print(f'medians of {args.rounds} rounds:')
    print(f'  evaluator        {ours:8.2f}')
    print(f'  replayed calls   {median["replayed"]:8.2f}  (the evaluator is {ours / median["replayed"]:.2f}x)')
    print(f'  minimum          {median["minimum"]:8.2f}  (the evaluator is {ours / median["minimum"]:.2f}x)')
    print(f'  naive            {median["naive"]:8.2f}  ({median["naive"] / ours:.1f}x the evaluator)')
    print(f'  naive, frames    {median["naive_frames"]:8.2f}  ({median["naive_frames"] / ours:.1f}x the evaluator)')
    result = {
        'us_per_arena_frame': round(ours, 3),
        'floor_us_per_arena_frame': round(median['replayed'], 3),
        'minimum_us_per_arena_frame': round(median['minimum'], 3),
        'naive_us_per_arena_frame': round(median['naive'], 3),
        'naive_frames_us_per_arena_frame': round(median['naive_frames'], 3),
        'rounds': {name: [round(v, 3) for v in values] for name, values in rounds.items()},
    }
    write_result(f'eval_speed_{args.task}_{args.agents}', result)


if __name__ == '__main__':
    main()
