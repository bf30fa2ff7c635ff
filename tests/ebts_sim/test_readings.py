"""The task models' structural readings: finger-frame directions, robots that block, photo occlusion."""

from __future__ import annotations

import cmath
import json
import math

import numpy as np
import pytest

from ebts_ga.core import HAND, BehaviorTable
from ebts_ga.core.tasks import CollectiveParams, HandParams, get_task
from ebts_ga.core.tasks.hand import finger_joint_velocities
from ebts_sim.collective import CollectiveEvaluator
from ebts_sim.collective.frame_numerics import block_robots, sensor_bits
from ebts_sim.hand import HandEvaluator

RADIUS = CollectiveParams().robot_radius
CONTACT = 2 * RADIUS
PX_PER_VELOCITY = 10.0  # a frame of 0.1 s at 0.01 m/px


# -- hand: direction_frame ---------------------------------------------------------------------
def moving(direction: str) -> np.ndarray:
    """A table whose every row moves the fingertip in ``direction`` (E, NE, N, ...)."""
    code = ('E', 'NE', 'N', 'NW', 'W', 'SW', 'S', 'SE').index(direction)
    return BehaviorTable.from_function(HAND, lambda s: {'move': 1, 'direction': code}).genome


@pytest.mark.parametrize('direction', ['W', 'NW', 'N'])  # away from the middle: no finger touches anything
def test_in_the_finger_frame_every_finger_moves_as_the_first_one_turned(direction):
    ev = HandEvaluator(4, HandParams(direction_frame='finger'))
    world = HandEvaluator(4, HandParams(direction_frame='world'))
    try:
        trace = ev.evaluate([moving(direction)], episodes=[0], record=True).traces[0]
        turns = np.exp(1j * np.array([m for _, m, _, _ in ev.world.layout]))
        assert not any(f['touching'].any() for f in trace.frames)
        # Until a joint reaches its limit: there, which joint the step cuts hangs on the last bit of a sine,
        # and a sine of the turned finger's angle rounds differently (one finger of four then drifts by 1 px).
        near = [np.any(np.minimum(f['q'] - ev.q_low, ev.q_high - f['q']) < math.radians(0.5)) for f in trace.frames]
        free = near.index(True) - 1  # the step into a limit is the first that may differ
        first = np.array([complex(*f['tips'][0]) for f in trace.frames[:free]])
        assert abs(first[-1] - first[0]) > 50  # the fingers really moved
        for finger in range(1, 4):
            tips = np.array([complex(*f['tips'][finger]) for f in trace.frames[:free]])
            np.testing.assert_allclose(tips, first * turns[finger], atol=1e-6)
        # in the world frame all fingers move in one direction: finger 2 is not finger 1 turned
        other = world.evaluate([moving(direction)], episodes=[0], record=True).traces[0]
        tips = np.array([complex(*f['tips'][1]) for f in other.frames[:free]])
        assert np.max(np.abs(tips - first * turns[1])) > 50
    finally:
        ev.close()
        world.close()


@pytest.mark.parametrize('frame', ['finger', 'world'])
def test_the_agents_joint_rates_are_the_evaluators_for_every_row_finger_and_frame(frame):
    params = HandParams(direction_frame=frame)
    ev = HandEvaluator(4, params)
    try:
        ev.evaluate([np.zeros(256, dtype=np.uint8)], episodes=[1])  # leaves the fingers in a start pose
        q = ev._q[:1]
        rows = np.array([[int(b) for b in f'{code:04b}'] for code in range(16)], dtype=np.uint8)
        for bits in rows:
            evaluator = ev.commands(np.repeat(bits[None, None], 4, axis=1))[0]
            for finger in range(4):
                agent = finger_joint_velocities(q[0, finger], bits, params, finger)
                assert agent.tolist() == evaluator[finger].tolist()
    finally:
        ev.close()


# -- collective: robot_contact ---------------------------------------------------------------
def blocked_moves(positions, velocities):
    """block_robots on one arena: (velocities after, blocked) for robots at ``positions`` [px]."""
    k = len(positions)
    bodies = np.array([list(positions) + [0j, 0j]], dtype=np.complex128)
    vx = np.array([v.real for v in velocities], dtype=np.float64)
    vy = np.array([v.imag for v in velocities], dtype=np.float64)
    blocked = np.zeros((1, k), dtype=bool)
    block_robots(bodies, vx, vy, PX_PER_VELOCITY, CONTACT, True, blocked)
    return vx + 1j * vy, blocked[0]


def random_scene(rng, k):
    """k robots that do not overlap, each within a move of another (so that they meet), with velocities [m/s]."""
    positions: list[complex] = [0j]
    while len(positions) < k:
        near = positions[rng.integers(len(positions))]
        p = near + (CONTACT + rng.uniform(0, 10)) * cmath.exp(1j * rng.uniform(-math.pi, math.pi))
        if all(abs(p - q) >= CONTACT for q in positions):
            positions.append(p)
    speeds = rng.choice([0.0, 0.2, 0.4, 0.6], k)
    velocities = [s * cmath.exp(1j * rng.uniform(-math.pi, math.pi)) for s in speeds]
    return positions, velocities


def test_a_robot_stops_where_it_touches_a_robot_that_stays_and_a_free_robot_keeps_its_bits():
    (chaser, stays), blocked = blocked_moves([0j, 43 + 0j], [0.6 + 0j, 0j])  # 3 px of a 6 px move are free
    assert chaser == pytest.approx(0.3) and stays == 0 and list(blocked) == [True, False]
    free = [0.6 * cmath.exp(0.3j), 0.2j]
    (a, b), blocked = blocked_moves([0j, 300 + 0j], free)
    assert [a, b] == free and not blocked.any()


def test_robots_that_touch_or_overlap_may_part_but_not_close_in():
    for gap in (CONTACT, CONTACT - 1.0):  # touching; overlapping by 1 px (a squeeze through the object)
        (closer, _), blocked = blocked_moves([0j, complex(gap, 0)], [0.4 + 0.3j, 0j])
        assert closer == 0 and blocked[0]
        (away, _), blocked = blocked_moves([0j, complex(gap, 0)], [-0.4 + 0.3j, 0j])
        assert away == -0.4 + 0.3j and not blocked.any()


def test_robots_meeting_head_on_stop_touching():
    (left, right), blocked = blocked_moves([0j, 50 + 0j], [0.6 + 0j, -0.6 + 0j])
    end = abs((50 + right * PX_PER_VELOCITY) - left * PX_PER_VELOCITY)
    assert end == pytest.approx(CONTACT) and blocked.all()


@pytest.mark.parametrize('k', [2, 3, 4, 8])
def test_no_move_brings_two_robots_closer_than_contact_and_the_robots_order_does_not_matter(k):
    rng = np.random.default_rng(k)
    cut = 0
    for _ in range(400):
        positions, velocities = random_scene(rng, k)
        after, blocked = blocked_moves(positions, velocities)
        ends = [p + v * PX_PER_VELOCITY for p, v in zip(positions, after, strict=True)]
        for i in range(k):
            for j in range(i + 1, k):
                assert abs(ends[i] - ends[j]) >= CONTACT * (1 - 1e-9)
        for v, w, b in zip(velocities, after, blocked, strict=True):
            # a move is cut (same direction, shorter) or kept bit for bit
            assert (w == v and not b) or (b and abs(w) < abs(v) and (w == 0 or abs(cmath.phase(w / v)) < 1e-9))
        cut += int(blocked.sum())
        order = rng.permutation(k)
        again, blocked_again = blocked_moves([positions[i] for i in order], [velocities[i] for i in order])
        assert again.tolist() == after[order].tolist() and blocked_again.tolist() == blocked[order].tolist()
    assert cut > 50  # the scenes were crowded enough to test anything


def chase(robot_contact: str) -> tuple[complex, complex, int]:
    """Robot 1 drives fast into robot 2, which has stopped, for 20 frames: both positions at the end, frames cut."""
    ev = CollectiveEvaluator(2, CollectiveParams(robot_contact=robot_contact))
    try:
        ev._start([0])
        start = [complex(-200, 100), complex(-150, 100)]  # 10 px apart, away from the object and the walls
        ev.world.reset_arena(0, np.array([[z.real, z.imag] for z in start]), (0.0, 0.0))
        ev._pos[0] = start
        ev._heading[0] = [0.0, 0.0]
        cut = 0
        for _ in range(20):
            ev.apply(np.array([[[6.0, 6.0], [0.0, 0.0]]]))
            cut += int(ev.last_blocked[0, 0]) if robot_contact == 'block' else 0
        return complex(ev._pos[0, 0]), complex(ev._pos[0, 1]), cut
    finally:
        ev.close()


def test_with_block_a_robot_cannot_move_another_and_with_shove_it_shoves_it():
    chaser, stays, cut = chase('block')
    assert stays == complex(-150, 100)  # not moved by a single bit
    assert abs(chaser - stays) == pytest.approx(CONTACT, abs=0.05) and cut >= 18
    chaser, shoved, _ = chase('shove')
    assert shoved.real > -150 + 30  # pushed along


# -- collective: photo_occlusion ---------------------------------------------------------------
def photo_bits(occluder_radius: float, between: complex) -> list[int]:
    """Robot 1's photo bits, facing the object at the origin from (-200, 200), with robot 2 at ``between``."""
    params = CollectiveParams()
    heading = math.atan2(-200, 200)
    bodies = np.array([[complex(-200, 200), between, 0j, complex(1000, 1000)]])  # robots, object, goal far away
    facing = np.array([[cmath.exp(1j * heading), cmath.exp(1j * heading)]])
    rotations = np.exp(1j * np.radians(np.array(params.photo_axes_deg)))
    bits = np.zeros((1, 2, 5), dtype=np.uint8)
    distance = np.zeros((1, 2, 2))
    fraction = np.full((1, 2, 3), 2.0)
    cos = math.cos(math.radians(params.photo_half_width_deg))
    sensor_bits(fraction, facing, bodies, rotations, params.photo_range, cos, occluder_radius, bits, distance)
    return bits[0, 0, 3:].tolist()


def test_a_robot_on_the_line_to_the_light_hides_it_only_with_occlusion():
    on_line, beside = complex(-100, 100), complex(-100, 160)
    assert photo_bits(0.0, on_line) == [1, 1]
    assert photo_bits(RADIUS, on_line) == [0, 0]
    assert photo_bits(RADIUS, beside) == [1, 1]  # 42 px off the line: more than a radius
    assert photo_bits(RADIUS, complex(-260, 260)) == [1, 1]  # behind the sensor


def test_occlusion_changes_what_an_evaluation_senses():
    genomes = np.random.default_rng(4).integers(0, 2, (6, 128), dtype=np.uint8)
    seen = {}
    for occlusion in (False, True):
        ev = CollectiveEvaluator(4, CollectiveParams(photo_occlusion=occlusion))
        try:
            seen[occlusion] = ev.evaluate(genomes).row_usage
        finally:
            ev.close()
    assert not np.array_equal(seen[False], seen[True])


# -- the readings as parameters --------------------------------------------------------------
def test_readings_are_checked_named_and_recorded_runs_without_them_keep_their_first_values():
    with pytest.raises(ValueError, match='direction_frame must be one of finger, world'):
        HandParams.from_dict({'direction_frame': 'palm'})
    with pytest.raises(ValueError, match='robot_contact must be one of block, shove'):
        CollectiveParams.from_dict({'robot_contact': 'bounce'})
    with pytest.raises(ValueError, match='photo_occlusion must be true or false'):
        CollectiveParams.from_dict({'photo_occlusion': 'yes'})
    for name, first in (('hand', {'direction_frame': 'world'}), ('collective', {'robot_contact': 'shove'})):
        task = get_task(name)
        recorded = task.params({}).to_dict()
        for reading in task.params_type.READINGS:
            del recorded[reading]
        assert task.recorded_params(2, recorded).readings() == {**task.params_type.READINGS, **first}
    hand = HandParams(direction_frame='finger')
    assert hand.reading_mismatch({'direction_frame': 'finger'}) is None
    assert hand.reading_mismatch(None) == 'direction_frame "world" (this model: "finger")'


def test_the_documented_readings_are_the_models_with_their_defaults():
    from ebts_ga.core.tasks.readings import READINGS

    for name in ('collective', 'hand'):
        task = get_task(name)
        documented = {r.name: r for r in READINGS if r.task == name}
        assert set(documented) == set(task.params_type.READINGS)
        defaults = task.params({}).to_dict()
        for reading, r in documented.items():
            assert json.dumps(defaults[reading]) == r.default and r.default in r.values
            for value in r.values:  # every documented value is a valid one
                assert task.params({reading: json.loads(value)}).readings()[reading] == json.loads(value)
    assert HandParams().direction_frame == 'finger' and CollectiveParams().robot_contact == 'block'
