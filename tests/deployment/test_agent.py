"""The agent node: a real process that reads standard sensor topics and applies its table."""

from __future__ import annotations

import json
import math
import subprocess
import time

import numpy as np
import pytest
from sensor_msgs.msg import JointState

from ebts_ga.core import COLLECTIVE, HAND, BehaviorTable, TableRecord, save_table
from ebts_ga.core.tasks import CollectiveParams, HandParams, get_task
from ebts_ga.core.tasks.collective import drive_command
from ebts_ga.core.tasks.hand import finger_joint_velocities
from ebts_msgs.msg import BehaviorTable as BehaviorTableMsg
from ebts_msgs.msg import Tactile
from support.agent_probe import COLLECTIVE_INPUTS, FINGERTIP_INPUTS, AgentProbe, light_msg, range_msg
from support.errors import one_error_line
from support.processes import wait_for

MAX_RANGE = CollectiveParams().ir_range * CollectiveParams().metres_per_px  # 0.6 m


def table_file(tmp_path, spec, seed, name='table.json', readings=None):
    """A random table file, evolved (it says) under ``readings`` (default: the task model's default ones)."""
    genome = np.random.default_rng(seed).integers(0, 2, spec.genome_length)
    readings = get_task(spec.task).params().readings() if readings is None else readings
    record = TableRecord(BehaviorTable(spec, genome), 1.0, {}, None, readings)
    return save_table(tmp_path / name, record), BehaviorTable(spec, genome)


def start_agent(procs, name, ns, **params):
    args = ['ros2', 'run', 'ebts_ga', 'agent', '--ros-args', '-r', f'__ns:={ns}']
    for key, value in params.items():
        args += ['-p', f'{key}:={value}']
    return procs.start(args, name)


def collective_readings(bits, variant):
    """Readings whose bits are ``bits``; ``variant`` picks among the encodings of each bit (REP 117)."""
    hit = [0.25, -math.inf, MAX_RANGE][variant % 3]  # a finite hit, a fixed-distance hit, the edge
    miss = [math.inf, 0.9, math.inf][variant % 3]  # nothing in range, or something beyond it
    readings = {
        t: range_msg(hit if b else miss, MAX_RANGE) for t, b in zip(list(COLLECTIVE_INPUTS)[:3], bits[:3], strict=True)
    }
    readings.update(
        {t: light_msg(3.5 if b else 0.0) for t, b in zip(list(COLLECTIVE_INPUTS)[3:], bits[3:], strict=True)}
    )
    return readings


@pytest.fixture
def collective_agent(procs, ros_env, tmp_path):
    path, table = table_file(tmp_path, COLLECTIVE, 5)
    agent = start_agent(procs, 'agent', '/robot1', table=path, sensor_timeout=0.6)
    probe = AgentProbe(int(ros_env['ROS_DOMAIN_ID']), '/robot1', COLLECTIVE_INPUTS, 'cmd_vel')
    try:
        probe.wait_connected()
        yield agent, probe, table
    finally:
        probe.close()


def test_every_row_is_looked_up_and_commanded(collective_agent):
    _, probe, table = collective_agent
    params = CollectiveParams()
    for row in range(32):  # in lockstep, as a world would: the next frame once the agent has answered
        bits = [(row >> k) & 1 for k in range(4, -1, -1)]
        probe.publish(collective_readings(bits, row), sec=row + 1)
        probe.wait_messages('trace', row + 1)
    traces = probe.wait_messages('trace', 32)
    commands = probe.wait_messages('command', 32)
    assert [t.header.stamp.sec for t in traces] == list(range(1, 33))
    for row, (trace, command) in enumerate(zip(traces, commands, strict=True)):
        assert trace.row == row and not trace.stopped and trace.agent == '/robot1'
        assert list(trace.sensor_bits) == [(row >> k) & 1 for k in range(4, -1, -1)]
        assert list(trace.actuator_bits) == table.rows[row].tolist()
        assert command.header.stamp.sec == row + 1 and command.header.frame_id == 'robot1/base_link'
        forward, turn = drive_command(table.rows[row], params)
        assert (command.twist.linear.x, command.twist.angular.z) == (forward, turn)


def test_an_invalid_reading_is_rejected_and_the_agent_goes_on(collective_agent, procs):
    agent, probe, table = collective_agent
    readings = collective_readings([1, 0, 0, 1, 0], 0)
    readings['ir/left'] = range_msg(math.nan, MAX_RANGE)  # REP 117: invalid
    probe.publish(readings, sec=1)
    time.sleep(0.2)
    probe.publish(collective_readings([0, 1, 1, 0, 1], 0), sec=2)
    traces = probe.wait_messages('trace', 1)
    time.sleep(0.3)
    assert [t.header.stamp.sec for t in probe.messages('trace')] == [2]
    assert traces[0].row == 0b01101
    wait_for(
        lambda: 'rejected reading (1 so far): ir/left: range is NaN' in procs.output(agent),
        10,
        what='the rejection to be logged',
    )
    assert agent.poll() is None


def test_without_input_the_agent_stops_the_robot_once(collective_agent, procs):
    agent, probe, _ = collective_agent
    probe.publish(collective_readings([1, 1, 1, 1, 1], 0), sec=1)
    probe.wait_messages('trace', 1)
    started = time.monotonic()
    traces = probe.wait_messages('trace', 2, timeout=10)
    assert time.monotonic() - started >= 0.3  # not before the timeout
    stop = probe.messages('command')[1]
    assert traces[1].stopped and (stop.twist.linear.x, stop.twist.angular.z) == (0.0, 0.0)
    time.sleep(1.5)
    assert len(probe.messages('trace')) == 2  # said once
    assert procs.output(agent).count('commanded a stop') == 1


def test_a_table_on_a_latched_topic_is_followed_between_steps(procs, ros_env, tmp_path):
    start_agent(procs, 'agent', '/robot2', table_topic='/test/best_table', task='collective')
    probe = AgentProbe(int(ros_env['ROS_DOMAIN_ID']), '/robot2', COLLECTIVE_INPUTS, 'cmd_vel')
    try:
        probe.wait_connected()
        first, second = (BehaviorTable(COLLECTIVE, np.full(128, v, dtype=np.uint8)) for v in (0, 1))
        wrong = BehaviorTable(HAND, np.ones(256, dtype=np.uint8))
        ours = CollectiveParams().readings()
        other = {**ours, 'photo_occlusion': not ours['photo_occlusion']}  # evolved under another model
        sent = [(first, ours), (wrong, ours), (second, other), (second, ours)]
        for n, (table, readings) in enumerate(sent):
            msg = BehaviorTableMsg()
            msg.task = table.spec.task
            msg.sensors, msg.actuators = list(table.spec.sensors.names), list(table.spec.actuators.names)
            msg.genome = table.genome.tolist()
            msg.fitness = float(n)
            msg.readings_json = json.dumps(readings)
            probe.table_pub.publish(msg)
            time.sleep(0.5)
            probe.publish(collective_readings([0, 0, 1, 0, 1], 0), sec=n + 1)
            probe.wait_messages('trace', n + 1)
        bits = [list(t.actuator_bits) for t in probe.messages('trace')]
        # the hand table and the table of another model were refused
        assert bits == [[0, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0], [1, 1, 1, 1]]
    finally:
        probe.close()


def test_a_fingertip_agent_commands_its_joints_through_the_simulator_kinematics(procs, ros_env, tmp_path):
    path, table = table_file(tmp_path, HAND, 9)
    start_agent(procs, 'agent', '/finger2', table=path, finger=2)
    probe = AgentProbe(
        int(ros_env['ROS_DOMAIN_ID']), '/finger2', FINGERTIP_INPUTS, 'joint_velocity_controller/commands'
    )
    params = HandParams()
    try:
        probe.wait_connected()
        q0 = params.start_joint_angles(2)[1]
        cases = [([0.0, 0.0, 0.0], q0), ([0.5, 0.0, 3.0], q0 + 0.1), ([0.03, 1.0, 0.0], q0 - 0.2)]
        for sec, (forces, q) in enumerate(cases, start=1):
            joints = JointState(name=['finger1_elbow', 'finger1_base'], position=[float(q[1]), float(q[0])])
            tactile = Tactile(names=['left', 'center', 'right'], normal_forces=forces)
            probe.publish({'joint_states': joints, 'tactile': tactile}, sec=sec)
            probe.wait_messages('trace', sec)
        traces = probe.wait_messages('trace', 3)
        commands = probe.wait_messages('command', 3)
        expected_bits = [[0, 0, 0, 0, 0, 0], [1, 0, 0, 0, 1, 1], [0, 1, 1, 0, 0, 0]]
        for (_, q), trace, command, bits in zip(cases, traces, commands, expected_bits, strict=True):
            assert list(trace.sensor_bits) == bits
            actuators = table.rows[trace.row]
            assert list(command.data) == finger_joint_velocities(q, actuators, params, 1).tolist()
    finally:
        probe.close()


@pytest.mark.parametrize(
    'params,message',
    [
        ({'task': 'hand'}, "expected task 'hand'"),
        ({'table_topic': '/x'}, 'give exactly one of table'),
        ({'sync': 'sometimes'}, 'sync must be stamp or latest'),
        ({'task_params': "'{\"warp\": 1}'"}, 'unknown CollectiveParams parameters: warp'),
    ],
)
def test_a_table_or_setting_that_does_not_fit_ends_the_agent_before_it_publishes(ros_env, tmp_path, params, message):
    path, _ = table_file(tmp_path, COLLECTIVE, 1)
    args = ['ros2', 'run', 'ebts_ga', 'agent', '--ros-args', '-r', '__ns:=/robot1', '-p', f'table:={path}']
    for key, value in params.items():
        args += ['-p', f'{key}:={value}']
    probe = AgentProbe(int(ros_env['ROS_DOMAIN_ID']), '/robot1', COLLECTIVE_INPUTS, 'cmd_vel')
    try:
        result = subprocess.run(args, env=ros_env, capture_output=True, text=True, timeout=60)
        time.sleep(0.5)
        assert result.returncode == 2 and message in one_error_line('agent', result)
        assert probe.messages('trace') == [] and probe.messages('command') == []
    finally:
        probe.close()


@pytest.mark.parametrize(
    'table_readings,task_params',
    [
        ({'robot_contact': 'shove', 'photo_occlusion': False}, {'robot_contact': 'block'}),
        ({}, {'robot_contact': 'block', 'photo_occlusion': True}),  # a file from before readings: shove, unoccluded
    ],
)
def test_a_table_evolved_under_other_readings_ends_the_agent_with_one_line(
    ros_env, tmp_path, table_readings, task_params
):
    path, _ = table_file(tmp_path, COLLECTIVE, 1, readings=table_readings)
    if not table_readings:  # no "readings" key at all
        doc = json.loads(path.read_text())
        del doc['readings']
        path.write_text(json.dumps(doc))
    args = ['ros2', 'run', 'ebts_ga', 'agent', '--ros-args', '-r', '__ns:=/robot1', '-p', f'table:={path}']
    args += ['-p', f'task_params:={json.dumps(json.dumps(task_params))}']
    result = subprocess.run(args, env=ros_env, capture_output=True, text=True, timeout=60)
    line = one_error_line('agent', result)
    assert result.returncode == 2 and 'was evolved under other readings of the task model' in line
    assert 'robot_contact "shove" (this model: "block")' in line
