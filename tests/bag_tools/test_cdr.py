"""The codec (rosbags, typestore from the definitions) reads what rclpy writes, slack included; canonical() zeroes."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from nav_msgs.msg import Odometry
from rclpy.serialization import serialize_message
from rosbags.typesys import Stores, get_typestore
from rosbags.typesys.store import Typestore
from visualization_msgs.msg import Marker, MarkerArray

from ebts_ga.recording.cdr import CdrError, MessageCodec, compiled
from ebts_ga.recording.msgdefs import message_definition
from ebts_msgs.msg import AgentStep, EpisodeResult, Individual


def codec(type_name: str) -> MessageCodec:
    return compiled(type_name, message_definition(type_name))


def rosbags_store(type_name: str) -> Typestore:
    from rosbags.typesys import get_types_from_msg

    store = get_typestore(Stores.ROS2_JAZZY)
    store.register(get_types_from_msg(message_definition(type_name), type_name))
    return store


def individual(run_id='run', worker='w1', fitness=12.5) -> Individual:
    return Individual(
        run_id=run_id,
        generation=3,
        index=7,
        bits=[1, 0, 1, 1] * 32,
        fitness=fitness,
        episodes=[
            EpisodeResult(episode=i, e1=0.5 * i, e2=0.25, delivery_frame=-1, final_distance=3.0) for i in range(8)
        ],
        row_usage=list(range(32)),
        worker_id=worker,
    )


def test_an_individual_decodes_as_rosbags_decodes_it():
    data = serialize_message(individual())
    mine = codec('ebts_msgs/msg/Individual').decode(data)
    theirs = rosbags_store('ebts_msgs/msg/Individual').deserialize_cdr(data, 'ebts_msgs/msg/Individual')
    assert mine['run_id'] == theirs.run_id == 'run'
    assert list(mine['bits']) == theirs.bits.tolist()
    assert mine['row_usage'] == theirs.row_usage.tolist()
    assert [e['e1'] for e in mine['episodes']] == [e.e1 for e in theirs.episodes]
    assert [e['delivery_frame'] for e in mine['episodes']] == [-1] * 8
    assert mine['worker_id'] == 'w1' and mine['fitness'] == 12.5


def test_nested_arrays_of_messages_and_fixed_arrays_decode():
    markers = MarkerArray(markers=[Marker(ns=f'n{i}', id=i, text='x' * i) for i in range(5)])
    decoded = codec('visualization_msgs/msg/MarkerArray').decode(serialize_message(markers))
    assert [m['id'] for m in decoded['markers']] == list(range(5))
    assert [m['text'] for m in decoded['markers']] == ['x' * i for i in range(5)]
    odom = Odometry()
    odom.pose.covariance[7] = 2.5
    odom.twist.twist.angular.z = -1.0
    decoded = codec('nav_msgs/msg/Odometry').decode(serialize_message(odom))
    assert len(decoded['pose']['covariance']) == 36 and decoded['pose']['covariance'][7] == 2.5
    assert decoded['twist']['twist']['angular']['z'] == -1.0


def test_canonical_zeroes_stale_padding_and_exactly_that():
    c = codec('ebts_msgs/msg/AgentStep')
    raw = []
    for i in range(20):  # the same short message, each after a different longer one
        serialize_message(AgentStep(agent='/x' * i + '/long_agent', sensor_names=['abcdefg' * i]))
        raw.append(serialize_message(AgentStep(agent='/r', sensor_names=['a'], row=5)))
    # rclpy can leave stale bytes in the alignment gaps (the writer's defect (a)); whether it does depends on its
    # allocator, so stale bytes are also written here, into every byte the codec zeroes
    base = c.canonical(raw[0])
    gaps = [i for i in range(len(base)) if _zeroed(c, base, i)]
    assert gaps  # AgentStep has alignment gaps, and canonical zeroes them
    assert all(c.decode(_flipped(base, [i])) == c.decode(base) for i in gaps)  # ... and only bytes that carry nothing
    stale = _flipped(base, gaps)
    forms = [*raw, stale]
    canonical = [c.canonical(r) for r in forms]
    # one byte string, of the same length, decoding the same
    assert set(canonical) == {base}
    assert len(base) == len(raw[0])
    assert all(c.decode(k) == c.decode(r) for r, k in zip(forms, canonical, strict=True))


def _zeroed(c, base: bytes, i: int) -> bool:
    """Whether the codec gives ``base`` back with byte i changed (a header or length byte changed is refused)."""
    try:
        return c.canonical(_flipped(base, [i])) == base
    except CdrError:
        return False


def _flipped(data: bytes, positions: list[int]) -> bytes:
    changed = bytearray(data)
    for i in positions:
        changed[i] ^= 0xAB
    return bytes(changed)


def test_truncated_and_trailing_bytes_are_cdr_errors():
    c = codec('ebts_msgs/msg/Individual')
    data = serialize_message(individual())
    with pytest.raises(CdrError):
        c.decode(data[: len(data) // 2])
    with pytest.raises(CdrError):
        c.decode(data + b'\0' * 8)
    with pytest.raises(CdrError):
        c.decode(b'\x07\x07' + data[2:])  # unknown encapsulation


@settings(max_examples=300, deadline=None)
@given(st.binary(max_size=600))
def test_any_bytes_decode_or_give_a_cdr_error(data):
    c = codec('ebts_msgs/msg/Individual')
    try:
        c.decode(data)
    except CdrError:
        pass


@settings(max_examples=60, deadline=None)
@given(st.text(max_size=40), st.text(max_size=40), st.floats(allow_nan=True))
def test_strings_and_floats_round_trip(run_id, worker, fitness):
    decoded = codec('ebts_msgs/msg/Individual').decode(serialize_message(individual(run_id, worker, fitness)))
    assert decoded['run_id'] == run_id and decoded['worker_id'] == worker
    assert decoded['fitness'] == fitness or (math.isnan(fitness) and math.isnan(decoded['fitness']))


def test_rclpy_slack_after_empty_sequences_of_8_byte_numbers_is_accepted():
    from sensor_msgs.msg import JointState

    c = codec('sensor_msgs/msg/JointState')
    data = serialize_message(JointState(name=['abcd', 'e'], position=[], velocity=[0.5], effort=[2.0]))
    decoded = c.decode(data)
    assert (decoded['position'], decoded['velocity'], decoded['effort']) == ([], [0.5], [2.0])
    assert c.slack == 3 + 3 * 8
    assert codec('ebts_msgs/msg/Individual').slack == 3  # no such sequences: only the final padding
