"""``bag play`` (timing, pause/resume, recorded QoS), ``ebts_sim replay`` and ``bag play --verify-agent``."""

from __future__ import annotations

import json
import time

import numpy as np
import pytest
from rclpy.qos import DurabilityPolicy
from rosgraph_msgs.msg import Clock
from std_srvs.srv import Trigger

from conftest import run_cmd
from ebts_ga.core import BehaviorTable, TableRecord, get_task, save_table
from ebts_ga.recording.bag_files import open_bag
from ebts_ga.ros import interfaces as ifc
from ebts_ga.tools.synthetic_run import STEP, T0
from ebts_msgs.msg import GenerationStats
from ebts_msgs.srv import SetRate
from support.bags import write_run_bag
from support.errors import one_error_line
from support.probe_node import ProbeNode
from support.processes import wait_for

GENERATIONS = 6


def replay(run_dir, *args):
    return run_cmd(['ros2', 'run', 'ebts_sim', 'replay', str(run_dir), *map(str, args)], timeout=120)


class StatsProbe(ProbeNode):
    def __init__(self, domain_id: int):
        super().__init__(domain_id, 'ebts_test_play_probe')
        self.stats = self.node.create_subscription(
            GenerationStats, ifc.GENERATIONS.name, self.keeper('stats'), ifc.GENERATIONS.qos
        )
        self.node.create_subscription(Clock, '/clock', self.keeper('clock'), 10)
        self.resume = self.node.create_client(Trigger, '/rosbag2_player/resume')
        self.start()


def test_play_publishes_at_the_recorded_timing_after_resume_with_the_recorded_qos(procs, ros_env, tmp_path):
    run_dir, _ = write_run_bag(tmp_path, generations=GENERATIONS, population=4)
    probe = StatsProbe(int(ros_env['ROS_DOMAIN_ID']))
    try:
        rate = 0.25
        player = procs.start(
            ['ros2', 'run', 'ebts_ga', 'bag', 'play', str(run_dir), '--start-paused', '--rate', str(rate)], 'play'
        )
        wait_for(lambda: probe.node.count_publishers(ifc.GENERATIONS.name) > 0, 20, what='the player')
        wait_for(lambda: probe.resume.service_is_ready(), 20, what='~/resume')
        time.sleep(1.0)
        assert probe.messages('stats') == []  # paused: nothing played
        infos = probe.node.get_publishers_info_by_topic(ifc.RUN_INFO.name)
        assert [i.qos_profile.durability for i in infos] == [DurabilityPolicy.TRANSIENT_LOCAL]  # latched as recorded
        assert probe.call(probe.resume, Trigger.Request(), what='the player resumed').success
        wait_for(lambda: len(probe.messages('stats')) == GENERATIONS, 30, what='every generation')
        assert [m.generation for m in probe.messages('stats')] == list(range(GENERATIONS))
        arrivals = probe.arrivals('stats')
        recorded_span = (GENERATIONS - 1) * 6 * STEP / 1e9  # 6 messages per generation of 4 individuals
        assert arrivals[-1] - arrivals[0] >= 0.8 * recorded_span / rate
        player.wait(30)
        assert player.returncode == 0, procs.output(player)
    finally:
        probe.close()


def test_play_from_an_offset_with_a_clock_and_a_loop(procs, ros_env, tmp_path):
    run_dir, _ = write_run_bag(tmp_path, generations=GENERATIONS, population=4)
    probe = StatsProbe(int(ros_env['ROS_DOMAIN_ID']))
    try:
        offset = 3 + 6 * 3  # in steps: past the run info, 2 worker events and generations 0..2
        argv = ['ros2', 'run', 'ebts_ga', 'bag', 'play', str(run_dir), '--start-offset', str(offset * STEP / 1e9)]
        player = procs.start(
            [*argv, '--rate', '0.5', '--clock', '50', '--loop', '--delay', '0.5', '--start-paused'], 'play'
        )
        # Volatile stats reach only matched subscribers: play once both ends have matched (a CI run missed the first).
        wait_for(lambda: probe.stats.get_publisher_count() > 0, 20, what='the player matched')
        assert probe.call(probe.resume, Trigger.Request(), what='the player resumed').success
        wait_for(lambda: len(probe.messages('stats')) >= 2 * (GENERATIONS - 3), 60, what='two loops')
        generations = [m.generation for m in probe.messages('stats')]
        assert generations[: 2 * (GENERATIONS - 3)] == [3, 4, 5] * 2  # from the offset, then again
        clock = [m.clock.sec * 10**9 + m.clock.nanosec for m in probe.messages('clock')]
        assert len(clock) >= 10
        assert all(T0 + offset * STEP <= c <= T0 + (3 + 6 * GENERATIONS) * STEP for c in clock)  # the bag's time
        assert player.poll() is None  # looping until stopped
    finally:
        probe.close()


class PlayerClient(ProbeNode):
    """Hears the remapped stats, and calls every service of rosbag2_player."""

    def __init__(self, domain_id: int):
        super().__init__(domain_id, 'ebts_test_player_client')
        self.node.create_subscription(GenerationStats, '/stats_again', self.keeper('stats'), ifc.GENERATIONS.qos)
        self.node.create_subscription(GenerationStats, ifc.GENERATIONS.name, self.keeper('original'), 10)
        self.clients = {
            name: self.node.create_client(Trigger, f'/rosbag2_player/{name}')
            for name in ('pause', 'resume', 'toggle_paused', 'is_paused', 'play_next')
        }
        self.clients['set_rate'] = self.node.create_client(SetRate, '/rosbag2_player/set_rate')
        self.start()

    def trigger(self, name: str, resend: bool = False) -> Trigger.Response:
        return self.call(self.clients[name], Trigger.Request(), what=f'~/{name}', resend=resend)


def test_the_player_is_rosbag2_player_with_its_services_and_plays_what_the_flags_choose(procs, ros_env, tmp_path):
    run_dir, _ = write_run_bag(tmp_path, generations=GENERATIONS, population=4)
    client = PlayerClient(int(ros_env['ROS_DOMAIN_ID']))
    try:
        argv = [
            'ros2',
            'run',
            'ebts_ga',
            'bag',
            'play',
            str(run_dir),
            '-p',
            '-e',
            'generation|best',
            '-x',
            'best_table',
        ]
        player = procs.start([*argv, '--remap', '/ebts/generation_stats:=/stats_again', '--rate', '0.2'], 'play')
        wait_for(lambda: all(c.service_is_ready() for c in client.clients.values()), 30, what='the services')
        wait_for(lambda: client.node.count_publishers('/stats_again') > 0, 20, what='the remapped publisher')
        graph = client.node.get_node_names_and_namespaces
        wait_for(lambda: ('rosbag2_player', '/') in graph(), 20, what='the node rosbag2_player')
        assert client.node.count_publishers(ifc.GENERATIONS.name) == 0  # remapped, not played twice
        assert client.node.count_publishers('/ebts/best_table') == 0  # -x
        assert client.node.count_publishers(ifc.RUN_INFO.name) == 0  # not chosen by -e
        assert client.trigger('is_paused', resend=True).success  # -p
        assert not client.call(client.clients['set_rate'], SetRate.Request(rate=0.0), what='set_rate 0').success
        time.sleep(1.0)
        assert client.messages('stats') == []
        assert client.trigger('play_next').success
        wait_for(lambda: len(client.messages('stats')) == 1, 20, what='the next message')
        time.sleep(1.0)  # paused again after it: nothing more
        assert [m.generation for m in client.messages('stats')] == [0]
        rate = 0.05  # the 4 x 6 steps from generation 1's stats to the last ones take 4.8 s (1.2 s at --rate 0.2)
        assert client.call(client.clients['set_rate'], SetRate.Request(rate=rate), what='set_rate').success
        assert client.trigger('toggle_paused').message == 'resumed'
        assert not client.trigger('is_paused', resend=True).success
        wait_for(lambda: len(client.messages('stats')) == GENERATIONS, 60, what='every generation')
        assert [m.generation for m in client.messages('stats')] == list(range(GENERATIONS))
        arrivals = client.arrivals('stats')
        assert arrivals[-1] - arrivals[1] >= 0.8 * (GENERATIONS - 2) * 6 * STEP / 1e9 / rate  # at the new rate
        assert client.messages('original') == []
        player.wait(30)
        assert player.returncode == 0, procs.output(player)
        assert 'Playing ' in procs.output(player) and f'{GENERATIONS} messages on 1 topics' in procs.output(player)
    finally:
        client.close()


def test_play_stops_at_the_playback_limits(procs, ros_env, tmp_path):
    run_dir, _ = write_run_bag(tmp_path, generations=GENERATIONS, population=4)
    probe = StatsProbe(int(ros_env['ROS_DOMAIN_ID']))
    try:
        until = T0 + (3 + 6 * 2) * STEP  # the stats of generations 0 and 1 (6 messages per generation)
        argv = [
            'ros2',
            'run',
            'ebts_ga',
            'bag',
            'play',
            str(run_dir),
            '--start-paused',
            '--topics',
            ifc.GENERATIONS.name,
        ]
        player = procs.start([*argv, '--playback-until-nsec', str(until), '--rate', '2'], 'play')
        wait_for(lambda: probe.stats.get_publisher_count() > 0, 20, what='the player matched')
        assert probe.call(probe.resume, Trigger.Request(), what='the player resumed').success
        player.wait(30)
        assert player.returncode == 0, procs.output(player)
        assert [m.generation for m in probe.messages('stats')] == [0, 1]
    finally:
        probe.close()


def test_replay_reproduces_a_recorded_individual_bit_for_bit_and_writes_its_world(tmp_path):
    run_dir, _ = write_run_bag(tmp_path, generations=2, population=3, evaluate=True)
    out = tmp_path / 'replay'
    result = replay(run_dir, '--generation', '1', '--index', '2', '--episode', '3', '--output-dir', out)
    assert result.returncode == 0, result.stderr
    assert 'generation 1 individual 2: fitness' in result.stdout and 'identical to the record' in result.stdout
    assert (out / 'g1_i2_episode3.png').stat().st_size > 0 and (out / 'g1_i2_episode3.gif').stat().st_size > 0
    world = out / 'g1_i2_world'
    assert run_cmd(['ros2', 'run', 'ebts_ga', 'bag', 'check', str(world)]).returncode == 0
    summary = json.loads(run_cmd(['ros2', 'run', 'ebts_ga', 'bag', 'info', str(world), '--json']).stdout)
    run = open_bag(run_dir)
    recorded = [run.decode(m) for m in run.topic_messages('/ebts/individuals')]
    individual = next(i for i in recorded if (i['generation'], i['index']) == (1, 2))
    (episode,) = summary['deployment']['episodes']
    assert (episode['episode'], episode['e1'], episode['e2']) == (
        3,
        individual['episodes'][3]['e1'],
        individual['episodes'][3]['e2'],
    )
    topics = {t['name'] for t in summary['topics']}
    assert {
        '/clock',
        '/world/markers',
        '/world/object',
        '/robot1/odom',
        '/robot1/ir/front',
        '/robot2/cmd_vel',
        '/robot2/trace',
    } <= topics


def test_replay_of_a_record_that_the_physics_does_not_give_names_the_first_difference(tmp_path):
    run_dir, _ = write_run_bag(tmp_path, generations=1, population=2, evaluate=False)  # made-up fitness values
    result = replay(run_dir, '--best', '--output-dir', tmp_path / 'o')
    assert result.returncode == 4
    assert 'differs from its record: fitness: recorded' in one_error_line('replay', result)
    missing = replay(run_dir, '--generation', '5', '--index', '0')
    assert missing.returncode == 1 and 'no individual 0 of generation 5' in one_error_line('replay', missing)


@pytest.fixture(params=['collective', 'hand'])
def world_bag(request, tmp_path):
    """A world bag of one recorded individual (episode 0) of a task, the task and that individual's genome."""
    task = request.param
    run_dir, _ = write_run_bag(tmp_path, task=task, generations=1, population=2, evaluate=True)
    out = tmp_path / 'replay'
    result = replay(run_dir, '--generation', '0', '--index', '1', '--episode', '0', '--output-dir', out)
    assert result.returncode == 0, result.stderr
    assert run_cmd(['ros2', 'run', 'ebts_ga', 'bag', 'check', str(out / 'g0_i1_world')]).returncode == 0
    run = open_bag(run_dir)
    bits = [run.decode(m)['bits'] for m in run.topic_messages('/ebts/individuals')][1]
    return out / 'g0_i1_world', task, np.frombuffer(bits, dtype=np.uint8).copy()


def start_agents(procs, task, genome, tmp_path, name):
    spec = get_task(task).spec
    record = TableRecord(
        BehaviorTable(spec, genome), float('nan'), {'agents': 2}, None, get_task(task).params().readings()
    )
    table = save_table(tmp_path / f'{name}.json', record)
    prefix = 'robot' if task == 'collective' else 'finger'
    for i in (1, 2):
        argv = ['ros2', 'run', 'ebts_ga', 'agent', '--ros-args', '-r', f'__ns:=/{prefix}{i}', '-p', f'table:={table}']
        procs.start([*argv, '-p', f'finger:={i}'] if task == 'hand' else argv, f'{name}{i}')


def verify(env, bag_dir):
    return run_cmd(
        ['ros2', 'run', 'ebts_ga', 'bag', 'play', str(bag_dir), '--verify-agent', '--agent-timeout', '20'],
        env=env,
        timeout=180,
    )


def test_verify_agent_passes_the_recorded_table_and_names_the_first_difference_of_another(
    procs, ros_env, world_bag, tmp_path
):
    bag_dir, task, genome = world_bag
    start_agents(procs, task, genome, tmp_path, 'same')
    same = verify(ros_env, bag_dir)
    assert same.returncode == 0, same.stderr
    names = '/robot1, /robot2' if task == 'collective' else '/finger1, /finger2'
    assert f'270 frames of 2 agents ({names}) act as recorded' in same.stdout
    procs.stop_all()
    start_agents(procs, task, 1 - genome, tmp_path, 'other')  # every actuator bit flipped
    other = verify(ros_env, bag_dir)
    assert other.returncode == 4, other.stdout + other.stderr
    line = next(line for line in other.stderr.splitlines() if 'first difference' in line)
    assert 'frame 1 ' in line and 'actuator_bits' in line
