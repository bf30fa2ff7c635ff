#!/usr/bin/env python3
"""Benchmark: evaluation speed of a task against the raw PyBullet floor and a naive loop.

Measured in one run, on the same machine state:

* evaluator: the task's batched evaluator on ``--genomes`` random genomes x all
  episodes (arenas side by side in one world), in microseconds per
  arena-frame;
* floor: only the PyBullet calls the same arenas need per frame, in the
  evaluator's own world -- one step, a pose read per body, a velocity write
  per agent and the sensor rays -- nothing else;
* naive: a straightforward loop, one episode at a time in a world of its own,
  one ray call per sensor, per-agent table lookups and Python arithmetic.

Usage: bench/eval_speed.py --task collective --agents 2 [--genomes 10]
The last line of output is one JSON object with keys us_per_arena_frame,
floor_us_per_arena_frame and naive_us_per_arena_frame; a copy goes to
bench/results/eval_speed_<task>_<agents>.json.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np
import pybullet as pb

from ebts_ga.core import BehaviorTable
from ebts_sim.tasks import make_evaluator


def evaluator_us(evaluator, genomes: np.ndarray, repeats: int) -> float:
    frames = evaluator.scoring.frames
    arenas = len(genomes) * evaluator.episodes_per_evaluation
    best = math.inf
    for _ in range(repeats):
        start = time.perf_counter()
        evaluator.evaluate(genomes)
        best = min(best, time.perf_counter() - start)
    return best / (frames * arenas) * 1e6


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


def floor_us(evaluator, genomes: np.ndarray, repeats: int) -> float:
    """Replay exactly the PyBullet calls one evaluation makes per frame, and nothing else.

    One evaluation runs with the evaluator module's ``pb`` replaced by a
    recorder; then the arenas are reset to the same start and the recorded
    calls (rays, velocity or motor writes, steps, pose and contact reads) are
    replayed from a flat list. Same calls, same arguments, same physics: what
    the evaluator adds on top of this is its own cost.
    """
    module = sys.modules[type(evaluator).__module__]
    recorder = _CallRecorder(module.pb)
    module.pb = recorder
    try:
        evaluator.evaluate(genomes)
    finally:
        module.pb = recorder._real
    calls = recorder.calls
    episodes = [e for _ in range(len(genomes)) for e in range(evaluator.episodes_per_evaluation)]
    arenas = len(episodes)
    best = math.inf
    for _ in range(repeats):
        evaluator._active = arenas
        evaluator._begin(episodes)
        t0 = time.perf_counter()
        for fn, args, kwargs in calls:
            fn(*args, **kwargs)
        best = min(best, time.perf_counter() - t0)
    return best / (evaluator.scoring.frames * arenas) * 1e6


def collective_naive_us(agents: int, genomes: np.ndarray, params, spec) -> float:
    """One episode at a time, one world per episode, per-ray and per-agent Python."""
    p = params
    s = p.metres_per_px
    start = time.perf_counter()
    arena_frames = 0
    for genome in genomes:
        table = BehaviorTable(spec, genome)
        for episode in range(p.goal_count):
            c = pb.connect(pb.DIRECT)
            pb.setGravity(0, 0, 0, physicsClientId=c)
            pb.setTimeStep(p.frame_seconds, physicsClientId=c)
            half, t = p.field_half_size * s, p.wall_thickness * s
            for pos, ext in (([0, half + t / 2, 0], [half + 2 * t, t / 2, 0.5]),
                             ([0, -half - t / 2, 0], [half + 2 * t, t / 2, 0.5]),
                             ([half + t / 2, 0, 0], [t / 2, half + 2 * t, 0.5]),
                             ([-half - t / 2, 0, 0], [t / 2, half + 2 * t, 0.5])):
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
            for _ in range(p.scoring.frames):
                ox, oy, _ = pb.getBasePositionAndOrientation(obj, physicsClientId=c)[0]
                for i, body in enumerate(robots):
                    x, y, _ = pb.getBasePositionAndOrientation(body, physicsClientId=c)[0]
                    h = headings[i]
                    bits = []
                    for a in p.ir_angles_deg:
                        d = (math.cos(h + math.radians(a)), math.sin(h + math.radians(a)))
                        r0, r1 = p.robot_radius * s + 0.005, (p.robot_radius + p.ir_range) * s
                        hit = pb.rayTest([x + d[0] * r0, y + d[1] * r0, 0], [x + d[0] * r1, y + d[1] * r1, 0],
                                         physicsClientId=c)[0]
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
                    pb.resetBaseVelocity(body, [v * math.cos(h + w / 2) * k, v * math.sin(h + w / 2) * k, 0],
                                         [0, 0, 0], physicsClientId=c)
                    headings[i] = h + w
                pb.stepSimulation(physicsClientId=c)
                arena_frames += 1
            pb.disconnect(c)
    return (time.perf_counter() - start) / arena_frames * 1e6


NAIVE_LOOPS = {'collective': collective_naive_us}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--task', default='collective', choices=('collective', 'hand'))
    parser.add_argument('--agents', type=int, default=2)
    parser.add_argument('--genomes', type=int, default=10, help='genomes per batch (arenas = genomes x 8)')
    parser.add_argument('--repeats', type=int, default=3)
    parser.add_argument('--naive-genomes', type=int, default=1)
    args = parser.parse_args()
    evaluator = make_evaluator(args.task, args.agents)
    rng = np.random.default_rng(0)
    genomes = rng.integers(0, 2, (args.genomes, evaluator.spec.genome_length), dtype=np.uint8)
    arenas = args.genomes * evaluator.episodes_per_evaluation
    frames = evaluator.scoring.frames
    naive_loop = NAIVE_LOOPS[args.task]
    naive = naive_loop(args.agents, genomes[:args.naive_genomes], evaluator.params, evaluator.spec)
    ours = evaluator_us(evaluator, genomes, args.repeats)
    floor = floor_us(evaluator, genomes, args.repeats)
    print(f'{args.task}, {args.agents} agents, {arenas} arenas x {frames} frames:')
    print(f'  evaluator {ours:8.2f} us/arena-frame  ({ours / floor:.2f}x the floor)')
    print(f'  floor     {floor:8.2f} us/arena-frame  (PyBullet calls only)')
    print(f'  naive     {naive:8.2f} us/arena-frame  ({naive / ours:.1f}x the evaluator)')
    result = {'us_per_arena_frame': round(ours, 3), 'floor_us_per_arena_frame': round(floor, 3),
              'naive_us_per_arena_frame': round(naive, 3)}
    out = Path(__file__).resolve().parent / 'results'
    out.mkdir(exist_ok=True)
    (out / f'eval_speed_{args.task}_{args.agents}.json').write_text(json.dumps(result, indent=2) + '\n')
    print(json.dumps(result))


if __name__ == '__main__':
    main()
