"""The fallback `ros2` observes and controls the project's own running nodes, with ros2cli's output."""

from __future__ import annotations

import json
import signal

import numpy as np
import yaml

from conftest import run_cmd
from ebts_ga.core import COLLECTIVE, BehaviorTable, TableRecord, save_table
from ebts_ga.core.tasks import CollectiveParams
from support.processes import wait_for

# Listings answer from what discovery found in --spin-time (ros2cli's 0.5 s is short on a loaded 2-core
# machine); commands on one node or service wait for it instead.
SPIN = ['--spin-time', '2']


def ros2(env, *args, timeout=60):
    """One fallback `ros2` command, run to its end."""
    return run_cmd(['ros2', *args], env=env, timeout=timeout)


def listing(env, expected, *args):
    """The lines of a listing (``node list``...) once it shows ``expected``: discovery takes its time."""
    return wait_for(
        lambda: (lambda lines: lines if expected in lines else None)(ros2(env, *args, *SPIN).stdout.splitlines()),
        60,
        what=f'{expected} in ros2 {" ".join(args)}',
    )


def answered(env, *args):
    """A command's result once it succeeds (it fails while discovery has not yet found its topic)."""
    return wait_for(
        lambda: (lambda done: done if done.returncode == 0 else None)(ros2(env, *args, *SPIN)),
        60,
        what=f'ros2 {" ".join(args)} to succeed',
    )


def start_ros2(procs, name, *args):
    """A fallback `ros2` command that runs until stopped (echo, hz), output to ``name``.log."""
    return procs.start(['ros2', *args], name)


def test_a_lifecycle_agent_is_configured_activated_and_deactivated_and_its_parameters_read(ros_env, procs, tmp_path):
    genome = np.random.default_rng(3).integers(0, 2, COLLECTIVE.genome_length)
    record = TableRecord(BehaviorTable(COLLECTIVE, genome), 1.0, {}, None, CollectiveParams().readings())
    table = save_table(tmp_path / 'table.json', record)
    procs.start(
        ['ros2', 'run', 'ebts_ga', 'agent', '--ros-args', '-r', '__ns:=/robot1', '-p', f'table:={table}']
        + ['-p', 'autostart:=false', '-p', 'sensor_timeout:=0.7'],
        'agent',
    )
    agent = '/robot1/ebts_agent'
    listed = listing(ros_env, agent, 'node', 'list')
    assert not any(n.startswith('/_ros2cli') for n in listed)  # the command's own node is hidden
    assert any(n.startswith('/_ros2cli') for n in listing(ros_env, agent, 'node', 'list', '-a'))

    assert ros2(ros_env, 'lifecycle', 'get', agent).stdout == 'unconfigured [1]\n'
    for transition, state in [
        ('configure', 'inactive [2]'),
        ('activate', 'active [3]'),
        ('deactivate', 'inactive [2]'),
    ]:
        changed = ros2(ros_env, 'lifecycle', 'set', agent, transition)
        assert (changed.returncode, changed.stdout) == (0, 'Transitioning successful\n'), changed.stderr
        assert ros2(ros_env, 'lifecycle', 'get', agent).stdout == f'{state}\n'
    bogus = ros2(ros_env, 'lifecycle', 'set', agent, 'fly')
    assert bogus.returncode == 1
    assert bogus.stderr.startswith('Unknown transition requested, available ones are:\n- ')
    assert '- activate [3]' in bogus.stderr  # from inactive: what the node itself offers
    assert listing(ros_env, f'{agent}: inactive [2]', 'lifecycle', 'get') == [f'{agent}: inactive [2]']

    names = ros2(ros_env, 'param', 'list', agent).stdout.splitlines()
    assert '  autostart' in names and '  sensor_timeout' in names and names == sorted(names)
    assert ros2(ros_env, 'param', 'get', agent, 'sensor_timeout').stdout == 'Double value is: 0.7\n'
    assert ros2(ros_env, 'param', 'get', agent, 'autostart').stdout == 'Boolean value is: False\n'
    refused = ros2(ros_env, 'param', 'set', agent, 'sensor_timeout', '2.5')  # read once, at start
    assert refused.returncode == 1 and refused.stderr.startswith('Setting parameter failed')
    assert 'read-only' in refused.stderr, refused.stderr
    assert ros2(ros_env, 'param', 'get', agent, 'sensor_timeout').stdout == 'Double value is: 0.7\n'
    allowed = ros2(ros_env, 'param', 'set', agent, 'use_sim_time', 'true')
    assert (allowed.returncode, allowed.stdout) == (0, 'Set parameter successful\n'), allowed.stderr
    missing = ros2(ros_env, 'param', 'get', '/robot9/ebts_agent', 'autostart', '--timeout', '1')
    assert (missing.returncode, missing.stderr) == (1, 'Node not found\n')


def test_the_world_is_stepped_while_paused_resumed_and_its_clock_echoed_and_timed(ros_env, procs):
    procs.start(
        ['ros2', 'run', 'ebts_sim', 'world', '--ros-args', '-p', 'agents:=1', '-p', 'mode:=realtime']
        + ['-p', 'rate:=10.0', '-p', 'frames:=0', '-p', 'start_paused:=true', '-p', 'markers:=false'],
        'world',
    )
    world = '/ebts_world'
    services = listing(ros_env, f'{world}/step [ebts_msgs/srv/Step]', 'service', 'list', '-t')
    assert f'{world}/pause [std_srvs/srv/Trigger]' in services and services == sorted(services)
    assert all(not s.startswith('/_ros2cli') for s in services)

    clock = start_ros2(procs, 'echo_clock', 'topic', 'echo', '/clock', '--once', '--field', 'clock', *SPIN)
    wait_for(lambda: ros2(ros_env, 'topic', 'info', '/clock', *SPIN).stdout.endswith('Subscription count: 1\n'), 30)
    step = ros2(ros_env, 'service', 'call', f'{world}/step', 'ebts_msgs/srv/Step', '{frames: 3}')
    assert step.returncode == 0, step.stderr
    assert 'requester: making request: ebts_msgs.srv.Step_Request(frames=3)\n\nresponse:\n' in step.stdout
    assert "ebts_msgs.srv.Step_Response(success=True, message='3 frames to go'" in step.stdout
    assert clock.wait(30) == 0
    echoed = procs.output(clock)
    assert echoed.count('---\n') == 1 and echoed.startswith('sec: 0\nnanosec: ') and echoed.endswith('\n---\n')

    resumed = ros2(ros_env, 'service', 'call', f'{world}/resume', 'std_srvs/srv/Trigger')
    assert "message='resumed at frame 3')" in resumed.stdout, resumed.stdout + resumed.stderr
    hz = start_ros2(procs, 'hz_clock', 'topic', 'hz', '/clock', *SPIN)
    rates = wait_for(
        lambda: [float(x.split()[-1]) for x in procs.output(hz).splitlines() if x.startswith('average rate:')][2:],
        60,
        what='three rates from topic hz',
    )
    hz.send_signal(signal.SIGINT)
    assert hz.wait(10) == 0 and 'Traceback' not in procs.output(hz)
    assert all(5.0 < r < 15.0 for r in rates), rates  # the world steps at rate:=10
    assert '\tmin: ' in procs.output(hz) and ' window: ' in procs.output(hz)

    paused = ros2(ros_env, 'service', 'call', f'{world}/pause', 'std_srvs/srv/Trigger')
    assert 'Trigger_Response(success=True, message=' in paused.stdout
    frame = int(paused.stdout.split("message='paused at frame ")[1].split("'")[0])
    assert frame > 3
    bad = ros2(ros_env, 'service', 'call', f'{world}/step', 'ebts_msgs/srv/Step', '{steps: 3}')
    assert bad.returncode == 1 and bad.stderr.startswith('Failed to populate field: ')
    assert ros2(ros_env, 'service', 'call', f'{world}/step', 'ebts_msgs/srv/Nope').stderr == (
        'The passed service type is invalid\n'
    )


def test_a_running_evolution_is_listed_and_its_generation_stats_echoed_whole_and_by_field(ros_env, procs, tmp_path):
    procs.start(
        ['ros2', 'run', 'ebts_ga', 'coordinator', '--ros-args', '-p', 'generations:=2000', '-p', 'workers:=1']
        + ['-p', f'output_dir:={tmp_path}', '-p', 'run_id:=observed', '-p', 'progress:=false'],
        'coordinator',
    )
    history_file = tmp_path / 'observed' / 'history.jsonl'
    wait_for(history_file.exists, 120, what='the first generation')
    topics = listing(ros_env, '/ebts/generation_stats [ebts_msgs/msg/GenerationStats]', 'topic', 'list', '-t')
    assert topics == sorted(topics) and '/rosout [rcl_interfaces/msg/Log]' in topics
    info = answered(ros_env, 'topic', 'info', '/ebts/generation_stats').stdout
    assert info.startswith('Type: ebts_msgs/msg/GenerationStats\nPublisher count: 1\nSubscription count: ')

    whole = ros2(ros_env, 'topic', 'echo', '/ebts/generation_stats', '--once', *SPIN, timeout=120)
    best = ros2(ros_env, 'topic', 'echo', '/ebts/generation_stats', '--once', '--field', 'best', *SPIN, timeout=120)
    assert whole.returncode == 0 and best.returncode == 0, whole.stderr + best.stderr
    assert whole.stdout.endswith('\n---\n') and whole.stdout.count('---') == 1
    stats = yaml.safe_load(whole.stdout.removesuffix('---\n'))
    assert list(stats)[:3] == ['run_id', 'generation', 'best'] and stats['run_id'] == 'observed'
    assert best.stdout.endswith('\n---\n') and best.stdout.count('\n') == 2

    def recorded(generation):
        history = [json.loads(line) for line in history_file.read_text().splitlines()]
        return next((h for h in history if h['generation'] == generation), None)

    row = wait_for(lambda: recorded(stats['generation']), 60, what='the echoed generation in history.jsonl')
    assert (stats['best'], stats['mean'], stats['worst']) == (row['best'], row['mean'], row['worst'])
    history = [json.loads(line) for line in history_file.read_text().splitlines()]
    assert float(best.stdout.split('\n')[0]) in {h['best'] for h in history}

    got = ros2(ros_env, 'param', 'get', '/ebts_coordinator', 'generations')
    assert got.stdout == 'Integer value is: 2000\n'
    missing_topic = ros2(ros_env, 'topic', 'echo', '/ebts/nothing', '--once', *SPIN)
    assert (missing_topic.returncode, missing_topic.stderr) == (
        1,
        'Could not determine the type for the passed topic\n',
    )
