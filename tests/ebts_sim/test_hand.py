"""The multi-fingered hand task: kinematics, tactile sensing, sanity tables, determinism."""

import math
import os
import signal
import subprocess
import sys

import numpy as np
import pytest

from ebts_ga.core import HAND, BehaviorTable, portable_math
from ebts_ga.core.tasks.finger_kinematics import damped_least_squares, forward, inverse, jacobian
from ebts_ga.core.tasks.hand import HandParams
from ebts_sim.evaluators import make_evaluator
from ebts_sim.hand import HandEvaluator

STOP = np.zeros(256, dtype=np.uint8)


@pytest.fixture(scope='module')
def hand():
    ev = HandEvaluator(2)
    yield ev
    ev.close()


def test_kinematics_inverse_forward_and_jacobian():
    base, mount = np.array([-200.0, 0.0]), 0.3
    for tip in ([-150.0, 150.0], [0.0, 50.0], [-100.0, -200.0]):
        q = inverse(base, mount, 160, 120, np.array(tip), -1.0)
        _, got = forward(base, mount, 160, 120, q)
        assert np.allclose(got, tip)
        jac = jacobian(mount, 160, 120, q)
        eps = 1e-6
        numeric = np.stack(
            [(forward(base, mount, 160, 120, q + eps * np.eye(2)[j])[1] - got) / eps for j in range(2)], axis=-1
        )
        assert np.allclose(jac, numeric, atol=1e-3)
        v = np.array([3.0, -4.0])
        qdot = damped_least_squares(jac, v, 1e-6)
        assert np.allclose(jac @ qdot, v, atol=1e-6)
    with pytest.raises(ValueError, match='out of reach'):
        inverse(base, 0.0, 160, 120, np.array([300.0, 0.0]), 1.0)


def test_layout_and_paper_defaults():
    p = HandParams()
    assert p.scoring.k2 == 1600.0 and p.scoring.frames == 270 and p.start_count == 8
    assert len(p.finger_layout(2)) == 2 and len(p.finger_layout(4)) == 4
    with pytest.raises(ValueError):
        p.finger_layout(5)
    assert HandParams.from_dict(p.to_dict()) == p
    with pytest.raises(ValueError, match='unknown HandParams parameters'):
        HandParams.from_dict({'thumbs': 2})
    starts = [p.object_start(e) for e in range(8)]
    assert all(math.isclose(math.hypot(*s), 120.0) for s in starts)


def test_all_stop_scores_exactly_the_undisturbed_e1(hand):
    ev = hand.evaluate([STOP]).evaluations[0]
    p = hand.params
    undisturbed = [p.scoring.k1 / portable_math.hypot(*p.object_start(e)) for e in range(8)]
    assert [e.e1 for e in ev.episodes] == undisturbed
    assert all(e.e2 == 0.0 for e in ev.episodes) and ev.fitness == sum(undisturbed)


def toward(direction_deg: float) -> np.ndarray:
    """Move in the 45-degree direction nearest ``direction_deg`` until any element feels a touch."""
    code = int(round((direction_deg % 360) / 45)) % 8

    def rule(s):
        touched = s['touch_left'] or s['touch_center'] or s['touch_right']
        return {'move': 0 if touched else 1, 'direction': code}

    return BehaviorTable.from_function(HAND, rule).genome


@pytest.mark.parametrize('episode', [0, 2, 3])  # objects a straight move of finger 1 can reach
def test_fingertip_moved_towards_the_object_touches_it_with_the_element_facing_it_and_stops(hand, episode):
    p = hand.params
    obj = np.array(p.object_start(episode))
    tip0 = np.array(hand.world.layout[0][2])
    heading = math.degrees(math.atan2(*(obj - tip0)[::-1]))
    trace = hand.evaluate([toward(heading)], episodes=[episode], record=True).traces[0]
    felt = [i for i, f in enumerate(trace.frames) if f['grades'][0].max() > 0]
    assert felt, 'the front elements never felt the object'
    # a frame's grades were sensed at its start, from where the previous frame left the finger
    before, f = trace.frames[felt[0] - 1], trace.frames[felt[0]]
    gap = np.hypot(*(before['tips'][0] - before['object']))
    assert gap <= p.fingertip_radius + p.object_radius + 1.0  # touching
    # the element felt is the one whose sector faces the object (geometry, not PyBullet's contact normal)
    towards = math.degrees(math.atan2(*(before['object'] - before['tips'][0])[::-1]) - before['distal'][0])
    towards = (towards + 180) % 360 - 180
    facing = [abs(towards - a) <= p.element_half_width_deg for a in p.element_angles_deg]
    assert facing.count(True) == 1 and list(f['grades'][0] > 0) == facing, (towards, f['grades'][0])
    # it set off at fingertip speed, was still moving the frame before it felt the object, and stops in that frame.
    # (Not "it arrived at fingertip speed": in episode 0 the elbow can reach its stop before the tip reaches the
    # object, and the tip then crawls: 1.2 px/frame on an AMD EPYC machine, though Intel Xeon ones passed that check.)
    step = [np.hypot(*(trace.frames[k]['tips'][0] - trace.frames[k - 1]['tips'][0])) for k in range(1, felt[0] + 1)]
    assert step[0] == pytest.approx(p.fingertip_speed, rel=0.1)
    assert step[-2] > 0.2 * p.fingertip_speed and step[-1] < 0.1


def test_tactile_grades_follow_the_thresholds():
    ev = HandEvaluator(1)
    forces = np.array([0.0, 0.01, 0.02, 0.03, 0.5, 0.6, 2.0, 5.0])  # thresholds 0.02, 0.5, 2.0 N
    assert list(ev.grade(forces)) == [0, 0, 1, 1, 2, 2, 3, 3]
    ev.close()


@pytest.mark.parametrize('seed', [0, 1])
def test_a_finger_that_touches_nothing_keeps_its_limits_and_speed_by_itself(seed):
    """The state straight from the dynamics, before any stop: a free finger obeys its commands."""
    ev = HandEvaluator(4)
    genomes = np.random.default_rng(seed).integers(0, 2, (3, 256), dtype=np.uint8)
    genomes[:, 0::4] = 1  # A1 = move in every row: the fingers keep going, into their limits
    result = ev.evaluate(genomes, episodes=[0, 5], record=True)
    speed, near = ev.params.fingertip_speed, math.radians(0.01)
    overshoot, steps, pressing = [], [], 0
    for trace in result.traces:
        touching = np.array([f['touching'] for f in trace.frames])  # (frames, k)
        free = ~touching[1:] & ~touching[:-1]  # nothing touched it in this frame or the one before
        tips = np.array([f['tips'] for f in trace.frames])
        q = np.array([f['q'] for f in trace.frames[1:]])
        overshoot.append(np.array([f['overshoot'] for f in trace.frames[1:]]).max(axis=-1)[free])
        steps.append(np.hypot(*np.diff(tips, axis=0).transpose(2, 0, 1))[free])
        at_limit = (np.abs(q - ev.q_low) < near) | (np.abs(q - ev.q_high) < near)
        pressing += int(at_limit.any(axis=-1)[free].sum())
    overshoot, steps = np.concatenate(overshoot), np.concatenate(steps)
    assert pressing > 100 and steps.max() > 0.9 * speed  # free fingers drove into their limits, and moved
    # past a limit by more than 0.01 deg, or faster than 2 % over fingertip_speed: at most 1 in 1,000
    # finger-frames (measured: none with 2 fingers; with 4, about 1 in 15,000 of each, unexplained)
    assert np.mean(overshoot > near) < 1e-3, np.degrees(np.sort(overshoot)[-5:])
    assert np.mean(steps > 1.02 * speed) < 1e-3, np.sort(steps)[-5:]
    ev.close()


def random_genomes(count, seed):
    return np.random.default_rng(seed).integers(0, 2, (count, 256), dtype=np.uint8)


@pytest.fixture(scope='module')
def reference():
    ev = HandEvaluator(2)
    pool = random_genomes(24, 3)
    results = ev.evaluate(pool).evaluations
    undisturbed = ev.evaluate([STOP]).evaluations[0].fitness
    moving = [i for i, r in enumerate(results) if r.fitness != undisturbed]
    assert len(moving) >= 3
    ev.close()
    return pool[moving[:3]], [results[i] for i in moving[:3]]


def test_identical_alone_batched_and_after_other_work(reference):
    genomes, want = reference
    ev = HandEvaluator(2)
    assert [ev.evaluate([g]).evaluations[0] for g in genomes] == want
    ev.evaluate(random_genomes(7, 8))
    mixed = np.concatenate([random_genomes(2, 9), genomes[::-1]])
    assert ev.evaluate(mixed).evaluations[2:] == want[::-1]
    ev.close()


def test_identical_in_another_process(reference):
    genomes, want = reference
    code = (
        'import sys, numpy as np; from ebts_sim.hand import HandEvaluator; '
        'g = np.array([[int(c) for c in a] for a in sys.argv[1:]], dtype=np.uint8); '
        'print(" ".join(e.fitness.hex() for e in HandEvaluator(2).evaluate(g).evaluations))'
    )
    out = subprocess.run(
        [sys.executable, '-c', code, *[''.join(map(str, g)) for g in genomes]],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip().splitlines()[-1].split() == [w.fitness.hex() for w in want]


def test_registry_builds_the_hand_task_with_overrides():
    ev = make_evaluator('hand', 4, {'fingertip_speed': 3.0})
    assert ev.params.fingertip_speed == 3.0 and ev.agents == 4 and ev.spec.genome_length == 256
    ev.close()
    with pytest.raises(ValueError):
        make_evaluator('hand', 2, {'fingertip_speed': 3.0, 'tentacles': 8})


def test_a_hand_world_keeps_no_file_while_it_simulates(tmp_path):
    # Killed with -9, a process cannot remove its files: the fingers' URDF exists only while arenas are built.
    code = (
        'import os, signal, numpy as np; from ebts_sim.hand import HandEvaluator; '
        'ev = HandEvaluator(2); n = ev.spec.genome_length; ev.evaluate(np.zeros((2, n), dtype=np.uint8)); '
        'ev.evaluate(np.ones((1, n), dtype=np.uint8)); os.kill(os.getpid(), signal.SIGKILL)'
    )
    killed = subprocess.run([sys.executable, '-c', code], env={**os.environ, 'TMPDIR': str(tmp_path)}, timeout=120)
    assert killed.returncode == -signal.SIGKILL
    assert list(tmp_path.iterdir()) == []
