"""The live world node: parameters, pause/step/resume, realtime mode."""

from __future__ import annotations

import re
import signal
import subprocess
import time

import numpy as np
import pytest
from rosgraph_msgs.msg import Clock
from std_srvs.srv import Trigger

from ebts_ga.core import COLLECTIVE, HAND, BehaviorTable, TableRecord, save_table
from ebts_ga.core.tasks import CollectiveParams, HandParams
from ebts_ga.ros import interfaces as ifc
from ebts_msgs.msg import WorldEpisode
from ebts_msgs.srv import Step
from support.errors import one_error_line
from support.probe_node import ProbeNode
from support.processes import wait_for
from support.sockets import bound_sockets


@pytest.mark.parametrize(
    'params,message',
    [
        (['-p', 'mode:=sometimes'], 'mode must be lockstep or realtime'),
        (['-p', 'agents:=9'], 'agents must be 1..8, got 9'),
        (['-p', "episodes:='1,x'"], 'episodes must be comma-separated integers'),
        (['-p', 'episode:=8'], 'episode must be 0..7'),
        (['-p', 'task:=hand', '-p', 'agents:=5'], 'agents must be 1..4'),
        (['-p', "task_params:='{\"warp\": 1}'"], 'unknown CollectiveParams parameters: warp'),
    ],
)
def test_bad_world_parameters_give_one_line(ros_env, params, message):
    result = subprocess.run(
        ['ros2', 'run', 'ebts_sim', 'world', '--ros-args', *params],
        env=ros_env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert result.returncode == 2 and message in one_error_line('world', result)


class WorldClient(ProbeNode):
    """Hears /clock and /world/episode, and calls the world's services."""

    def __init__(self, domain_id: int):
        super().__init__(domain_id, 'ebts_test_world_client')
        self.node.create_subscription(Clock, '/clock', self.keeper('clock'), ifc.SENSORS)
        self.node.create_subscription(WorldEpisode, '/world/episode', self.keeper('episode'), ifc.LATCHED)
        self.clients = {name: self.node.create_client(Trigger, f'/ebts_world/{name}') for name in ('pause', 'resume')}
        self.step = self.node.create_client(Step, '/ebts_world/step')
        self.start()

    @property
    def clocks(self) -> list[Clock]:
        return self.messages('clock')

    @property
    def episodes(self) -> list[WorldEpisode]:
        return self.messages('episode')


def start_agent(procs, tmp_path, **params):
    """One robot agent (/robot1) with a table that drives both wheels fast."""
    record = TableRecord(
        BehaviorTable(COLLECTIVE, np.ones(128, np.uint8)), None, {}, None, CollectiveParams().readings()
    )
    table = save_table(tmp_path / 't.json', record)
    args = ['ros2', 'run', 'ebts_ga', 'agent', '--ros-args', '-r', '__ns:=/robot1', '-p', f'table:={table}']
    return procs.start(args + [a for k, v in params.items() for a in ('-p', f'{k}:={v}')], 'agent')


def start_world(procs, **params):
    """A one-robot collective world."""
    args = ['ros2', 'run', 'ebts_sim', 'world', '--ros-args', '-p', 'agents:=1']
    return procs.start(args + [a for k, v in params.items() for a in ('-p', f'{k}:={v}')], 'world')


def test_a_paused_world_steps_on_request_and_resumes(procs, ros_env, tmp_path):
    start_agent(procs, tmp_path)
    client = WorldClient(int(ros_env['ROS_DOMAIN_ID']))
    try:
        world = start_world(procs, start_paused='true', markers='false')
        refused = client.call(client.step, Step.Request(frames=0))  # a refusal: safe to send again
        assert not refused.success and 'frames must be >= 1' in refused.message
        assert client.call(client.step, Step.Request(frames=5), resend=False).success  # 5 more frames if sent twice
        wait_for(lambda: len(client.clocks) >= 5, 30, what='5 frames')
        time.sleep(1.0)
        assert len(client.clocks) == 5 and client.episodes == []  # then it waits again
        assert [c.clock.nanosec for c in client.clocks] == [100_000_000 * k for k in range(1, 6)]
        sockets = bound_sockets(world.pid)
        assert sockets and all(sock.is_loopback for sock in sockets), sockets  # loopback only
        assert client.call(client.clients['resume'], Trigger.Request()).success
        wait_for(lambda: world.poll() is not None, 60, what='the world to finish its episode')
        assert world.returncode == 0 and len(client.clocks) == 270
        wait_for(lambda: client.episodes, 10, what='the episode result')
        assert client.episodes[0].stale_frames == 0 and client.episodes[0].frames == 270
    finally:
        client.close()


def test_a_realtime_world_runs_at_its_rate_with_the_latest_commands(procs, ros_env, tmp_path):
    start_agent(procs, tmp_path, sensor_qos='sensor_data')
    client = WorldClient(int(ros_env['ROS_DOMAIN_ID']))
    try:
        world = start_world(procs, mode='realtime', rate='40.0', frames='0')  # until stopped
        wait_for(lambda: len(client.clocks) >= 60, 60, what='60 realtime frames')
        world.send_signal(signal.SIGINT)
        world.wait(20)
        assert world.returncode == 0 and 'frames, 0 episodes' in procs.output(world)
        heard = [c.clock.sec + c.clock.nanosec * 1e-9 for c in client.clocks]
        assert heard == sorted(heard) and heard[1] - heard[0] == pytest.approx(0.1)  # sim time: 0.1 s a frame
        first, last = client.arrivals('clock')[0], client.arrivals('clock')[59]
        assert 59 / (last - first) < 60.0  # paced by the rate (40 Hz), not as fast as it can
    finally:
        client.close()


def test_a_fingertip_agent_answers_the_first_frame_in_time(procs, tmp_path):
    """The agent computes one command before it subscribes, so a lockstep world never waits on its first one.

    The world's 0.3 s timeout would reuse the previous command (a stale frame) if the agent's first
    command took longer: it did while numba built the kernels on first use, over a second here.
    """
    record = TableRecord(BehaviorTable(HAND, np.ones(256, np.uint8)), None, {}, None, HandParams().readings())
    table = save_table(tmp_path / 'finger.json', record)
    args = ['ros2', 'run', 'ebts_ga', 'agent', '--ros-args', '-r', '__ns:=/finger1', '-p', f'table:={table}']
    procs.start([*args, '-p', 'finger:=1'], 'agent')
    world = start_world(procs, task='hand', frames='10', command_timeout='0.3', markers='false')
    wait_for(lambda: world.poll() is not None, 60, what='the world to simulate 10 frames')
    out = procs.output(world)
    assert world.returncode == 0 and re.search(r'10 frames, 0 episodes, fitness \S+, 0 stale frames', out), out[-2000:]
