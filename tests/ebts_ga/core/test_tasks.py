"""Each task is defined once in the core: spec, paper defaults, checked parameters, agent counts, kinematics."""

import json
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from ebts_ga.core import COLLECTIVE, HAND, TASKS, get_task
from ebts_ga.core.tasks import CollectiveParams, HandParams, ScoringParams
from ebts_ga.core.tasks.finger_kinematics import forward, limited_joint_step
from ebts_ga.core.tasks.hand import fingertip_velocity, tactile_bits, tactile_grades


def test_the_registry_holds_both_tasks_with_the_paper_settings():
    assert sorted(TASKS) == ['collective', 'hand']
    collective, hand = get_task('collective'), get_task('hand')
    assert collective.spec is COLLECTIVE and collective.spec.genome_length == 128
    assert hand.spec is HAND and hand.spec.genome_length == 256
    assert (collective.paper_generations, collective.paper_mutation_rate) == (2000, 0.01)
    assert (hand.paper_generations, hand.paper_mutation_rate) == (1000, 0.10)
    with pytest.raises(ValueError, match='task must be one of collective, hand'):
        get_task('juggling')


@pytest.mark.parametrize('params', [CollectiveParams(), HandParams(), ScoringParams(k2=5.0)])
def test_parameters_survive_json_exactly(params):
    assert type(params).from_dict(json.loads(json.dumps(params.to_dict()))) == params


@pytest.mark.parametrize(
    'overrides,message',
    [
        ({'warp': 1}, 'unknown CollectiveParams parameters: warp'),
        ({'robot_radius': 'big'}, 'robot_radius must be a number'),
        ({'robot_radius': True}, 'robot_radius must be a number'),
        ({'goal_count': 2.5}, 'goal_count must be an integer'),
        ({'wheel_speeds': 3}, 'wheel_speeds must be a list'),
        ({'wheel_speeds': [0, 1, 'x', 3]}, r'wheel_speeds\[2\] must be a number'),
        ({'wheel_speeds': [0, 1, 2]}, 'wheel_speeds needs 4 values'),
        ({'scoring': 5}, 'scoring must be an object'),
        ({'scoring': {'k2': 'x'}}, 'scoring.k2 must be a number'),
        ({'scoring': {'k3': 1.0}}, 'unknown ScoringParams parameters: scoring.k3'),
        ({'robot_radius': -1.0}, 'robot_radius must be > 0'),
    ],
)
def test_bad_collective_parameters_are_one_clear_value_error(overrides, message):
    with pytest.raises(ValueError, match=message):
        CollectiveParams.from_dict(overrides)


def test_integers_are_accepted_for_floats_and_kept_as_floats():
    params = CollectiveParams.from_dict({'robot_radius': 25, 'wheel_speeds': [0, 1, 2, 3]})
    assert params.robot_radius == 25.0 and isinstance(params.robot_radius, float)
    assert params.wheel_speeds == (0.0, 1.0, 2.0, 3.0)


def test_allowed_agent_counts_come_from_the_parameters():
    collective, hand = get_task('collective'), get_task('hand')
    assert collective.checked_params(8).agent_counts() == range(1, 9)
    for bad in (0, 9):
        with pytest.raises(ValueError, match=f'agents must be 1..8, got {bad}'):
            collective.checked_params(bad)
    hand.checked_params(4)
    with pytest.raises(ValueError, match='agents must be 1..4'):
        hand.checked_params(5)
    one_finger = {'fingers': [list(map(list, [(-200.0, 0.0)])) + [0.0, [-150.0, 150.0], -1.0]]}
    assert hand.params(one_finger).agent_counts() == range(1, 2)


def test_a_hand_whose_fingers_cannot_reach_their_start_is_refused():
    with pytest.raises(ValueError, match='out of reach'):
        get_task('hand').checked_params(2, {'link_lengths': [10.0, 10.0]})
    with pytest.raises(ValueError, match='outside its joint limits'):
        get_task('hand').checked_params(2, {'elbow_limits_deg': [150.0, 160.0]})


@given(st.integers(0, 10**6))
def test_a_joint_step_never_passes_a_limit(seed):
    rng = np.random.default_rng(seed)
    p = HandParams()
    low, high = p.joint_limits(4)
    q = rng.uniform(low, high)
    bits = rng.integers(0, 2, (4, 4))
    velocity = fingertip_velocity(bits, 50.0 * rng.random())
    mounts = np.radians([f[1] for f in p.fingers])
    step = limited_joint_step(mounts, *p.link_lengths, q, velocity, p.dls_damping, low, high)
    assert np.all(q + step >= low - 1e-12) and np.all(q + step <= high + 1e-12)
    moving = bits[:, 0] == 1
    assert np.all(step[~moving] == 0.0)  # A1 = 0 holds the fingertip


@given(st.integers(0, 10**6))
def test_a_joint_step_never_moves_the_tip_faster_than_asked_even_at_a_limit(seed):
    rng = np.random.default_rng(seed)
    p = HandParams()
    low, high = p.joint_limits(4)
    # near a limit half of the time: a joint at or close to one of its stops
    q = np.where(rng.random((4, 2)) < 0.5, np.where(rng.random((4, 2)) < 0.5, low, high), rng.uniform(low, high))
    bits = np.column_stack([np.ones(4, dtype=int), rng.integers(0, 2, (4, 3))])
    speed = 5.0
    velocity = fingertip_velocity(bits, speed)
    mounts = np.radians([f[1] for f in p.fingers])
    bases = np.array([f[0] for f in p.fingers])
    step = limited_joint_step(mounts, *p.link_lengths, q, velocity, p.dls_damping, low, high)
    assert np.all(q + step >= low - 1e-12) and np.all(q + step <= high + 1e-12)
    moved = forward(bases, mounts, *p.link_lengths, q + step)[1] - forward(bases, mounts, *p.link_lengths, q)[1]
    assert np.all(np.hypot(*moved.T) <= speed * 1.05)  # 5 %: the step's second-order part


def test_a_small_step_moves_the_tip_the_way_the_table_chose():
    p = HandParams()
    q = p.start_joint_angles(2)
    mounts = np.radians([f[1] for f in p.fingers[:2]])
    bases = np.array([f[0] for f in p.fingers[:2]])
    low, high = p.joint_limits(2)
    for direction in range(8):
        bits = np.array([[1, (direction >> 2) & 1, (direction >> 1) & 1, direction & 1]] * 2)
        velocity = fingertip_velocity(bits, 1.0)
        step = limited_joint_step(mounts, *p.link_lengths, q, velocity, p.dls_damping, low, high)
        moved = forward(bases, mounts, *p.link_lengths, q + step)[1] - forward(bases, mounts, *p.link_lengths, q)[1]
        want = np.array([np.cos(np.radians(45 * direction)), np.sin(np.radians(45 * direction))])
        assert np.all(moved @ want > 0.5)  # mostly along the chosen direction (DLS shortens it a little)


def test_tactile_grades_and_bits_follow_the_thresholds():
    forces = np.array([[0.0, 0.019, 0.02, 0.49], [0.5, 1.9, 2.0, 9.0]])
    grades = tactile_grades(forces, (0.02, 0.5, 2.0))
    assert grades.tolist() == [[0, 0, 1, 1], [2, 2, 3, 3]]
    bits = tactile_bits(np.array([[0, 1, 2], [3, 0, 3]]))
    assert bits.tolist() == [[0, 0, 0, 1, 1, 0], [1, 1, 0, 0, 1, 1]]
    assert bits.dtype == np.uint8


def test_rep117_ranges_and_light_become_bits():
    from ebts_ga.core.tasks.collective import ir_bit, light_bit

    assert [ir_bit(v, 0.6) for v in (0.0, 0.59, 0.6, 0.61, math.inf, -math.inf)] == [1, 1, 1, 0, 0, 1]
    assert ir_bit(math.nan, 0.6) is None
    assert [light_bit(v, 0.0) for v in (0.0, 1e-9, 5.0)] == [0, 1, 1]
    assert light_bit(math.nan, 0.0) is None and light_bit(-1.0, 0.0) is None


def test_drive_commands_follow_the_evaluator_kinematics():
    from ebts_ga.core.tasks.collective import drive_command

    p = CollectiveParams()
    assert drive_command(np.array([0, 0, 0, 0]), p) == (0.0, 0.0)
    forward, turn = drive_command(np.array([1, 1, 1, 1]), p)  # both wheels fast: 6 px/frame straight on
    assert forward == pytest.approx(6 * p.metres_per_px / p.frame_seconds) and turn == 0.0
    forward, turn = drive_command(np.array([0, 0, 1, 1]), p)  # right wheel only: turn left
    assert forward == pytest.approx(3 * p.metres_per_px / p.frame_seconds)
    assert turn == pytest.approx(6 / (2 * p.robot_radius) / p.frame_seconds)
