"""The agents' codec, both ways: what the world encodes, an agent decodes to the evaluator's bits and commands."""

import itertools
import math

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from geometry_msgs.msg import TwistStamped
from std_msgs.msg import Float64MultiArray

from ebts_ga.core.tasks import CollectiveParams, HandParams
from ebts_ga.core.tasks.hand import tactile_bits, tactile_grades
from ebts_ga.ros.sensor_codec import CollectiveCodec, FingertipCodec, UnusableReadingError

STAMP = Time(sec=1, nanosec=0)


def test_every_wheel_level_pair_survives_the_round_trip_exactly():
    params = CollectiveParams()
    codec = CollectiveCodec(params, -1.0, 0.0)
    speeds = np.asarray(params.wheel_speeds)
    for bits in itertools.product((0, 1), repeat=4):
        wheels, exact = codec.decode_command(codec.command(np.array(bits), None, STAMP, 'r'))
        assert exact and wheels.tolist() == [speeds[bits[0] * 2 + bits[1]], speeds[bits[2] * 2 + bits[3]]]


def test_an_odd_or_broken_drive_command_is_snapped_or_refused():
    codec = CollectiveCodec(CollectiveParams(), -1.0, 0.0)
    odd = TwistStamped()
    odd.twist.linear.x, odd.twist.angular.z = 0.55, 0.01  # near "both wheels fast": 0.6 m/s straight on
    wheels, exact = codec.decode_command(odd)
    assert not exact and wheels.tolist() == [6.0, 6.0]
    odd.twist.linear.x = math.nan
    with pytest.raises(UnusableReadingError, match='not finite'):
        codec.decode_command(odd)


@pytest.mark.parametrize('seed', range(5))
def test_world_readings_decode_to_the_bits_the_evaluator_read(seed):
    rng = np.random.default_rng(seed)
    params = CollectiveParams()
    codec = CollectiveCodec(params, -1.0, 0.0)
    bits = rng.integers(0, 2, 5)
    fraction = rng.random(3)
    raw = {
        'ir_range': np.where(bits[:3] == 1, (params.ir_range - 0.5) * fraction + 0.5, params.ir_range),
        'photo_distance': np.where(bits[3:] == 1, rng.uniform(0.0, params.photo_range, 2), np.inf),
    }
    raw['ir_range'][0] = params.ir_range if bits[0] else raw['ir_range'][0]  # a hit exactly at the end of the ray
    readings = codec.encode(bits, raw, STAMP, 'robot1/base_link')
    assert codec.decode(readings).bits == bits.tolist()


def test_fingertip_readings_and_commands():
    params = HandParams()
    codec = FingertipCodec(params, 1, [])
    forces = np.array([0.0, 0.6, 2.5])
    q = params.start_joint_angles(2)[1]
    readings = codec.encode(np.zeros(6), {'forces': forces, 'q': q}, STAMP, 'finger2/fingertip')
    assert list(readings['joint_states'].name) == ['finger1_base', 'finger1_elbow']
    decoded = codec.decode(readings)
    assert decoded.bits == tactile_bits(tactile_grades(forces, params.force_thresholds)).tolist()
    assert np.array_equal(decoded.context, q)
    rates, exact = codec.decode_command(codec.command(np.array([1, 0, 1, 0]), decoded, STAMP, ''))
    assert exact and rates.shape == (2,) and np.any(rates != 0)
    with pytest.raises(UnusableReadingError, match='needs 2 finite joint rates'):
        codec.decode_command(Float64MultiArray(data=[0.1, 0.2, 0.3]))
    readings['tactile'].normal_forces = [0.1, -1.0, 0.0]
    with pytest.raises(UnusableReadingError, match='normal forces'):
        codec.decode(readings)
    readings['joint_states'].name = ['finger1_base']
    with pytest.raises(UnusableReadingError, match='no position for finger1_elbow'):
        codec.decode(readings)
