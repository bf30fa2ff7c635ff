"""deploy: world and agent processes over DDS reproduce the evaluator exactly, frame by frame."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import time
from collections import Counter
from pathlib import Path

import pytest
from rosbags.highlevel import AnyReader

from ebts_ga.core import BehaviorTable, TableRecord, save_table
from ebts_ga.core.tasks import BEHAVIOURS
from ebts_ga.run.config import RunConfig, resolve_run_config
from ebts_sim.deployment import DeploymentError, Recorded, first_difference, reference_run, resolve_target
from ebts_sim.local_evolution import evolve_locally
from support.bags import write_run_bag
from support.errors import one_error_line
from support.processes import children_of, gone, wait_for


@pytest.fixture(scope='module')
def evolved_tables(tmp_path_factory):
    """A table of each task evolved for a few generations: robots and fingers that move things."""
    out = {}
    for task, generations in (('collective', 12), ('hand', 8)):
        config = resolve_run_config(task=task, agents=2, generations=generations, seed=3)
        ga, usage = evolve_locally(config)
        genome, fitness = ga.best()
        path = tmp_path_factory.mktemp(task) / 'best_table.json'
        record = TableRecord(
            BehaviorTable(config.spec, genome), fitness, {'agents': 2}, usage, config.params().readings()
        )
        out[task] = save_table(path, record)
    return out


def deploy(env, target, out, *args, timeout=120):  # agents and world start, then about 1 s an episode
    return subprocess.run(
        ['ros2', 'run', 'ebts_sim', 'deploy', str(target), '--output-dir', str(out), '--no-progress', *args],
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


BLOCK = {'robot_contact': 'block', 'photo_occlusion': False}
FINGER = {'direction_frame': 'finger'}


@pytest.mark.parametrize(
    'task,agents,episodes,readings',
    [
        ('collective', 2, ['1', '4'], BLOCK),
        ('collective', 4, ['6'], BLOCK),
        ('collective', 4, ['2'], {'robot_contact': 'shove', 'photo_occlusion': False}),
        ('collective', 4, ['5'], {'robot_contact': 'block', 'photo_occlusion': True}),
        ('hand', 2, ['0', '5'], FINGER),
        ('hand', 4, ['3'], FINGER),
        ('hand', 4, ['6'], {'direction_frame': 'world'}),
    ],
)
def test_lockstep_deployment_reproduces_the_evaluator(
    ros_env, tmp_path, evolved_tables, task, agents, episodes, readings
):
    """Every reading of the task model, deployed, gives the evaluator's numbers: the table says which it needs."""
    table = tmp_path / 'table.json'
    doc = json.loads(evolved_tables[task].read_text())
    table.write_text(json.dumps({**doc, 'readings': readings}))
    out = tmp_path / 'deployment'
    args = ['--agents', str(agents)]
    for e in episodes:
        args += ['--episode', e]
    result = deploy(ros_env, table, out, *args)
    assert result.returncode == 0, result.stdout + result.stderr[-3000:]
    assert 'reproduces the evaluator exactly' in result.stdout
    lines = [line for line in result.stdout.splitlines() if line.startswith('episode ')]
    assert len(lines) == len(episodes) and all('(identical; 0 stale frames)' in line for line in lines)
    # the bag, read by rosbags: every frame of every agent recorded
    kind = 'robot' if task == 'collective' else 'finger'
    with AnyReader([out]) as reader:
        counts = Counter(c.topic for c, _, _ in reader.messages())
        results = [reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages() if c.topic == '/world/episode']
    frames = 270 * len(episodes)
    assert counts['/clock'] == frames
    for i in range(1, agents + 1):
        assert counts[f'/{kind}{i}/trace'] == frames and counts[f'/{kind}{i}/odom'] == frames
    assert [r.stale_frames for r in results] == [0] * len(episodes)
    target = resolve_target(table, agents)
    assert target.params.readings() == readings
    reference = reference_run(target, [int(e) for e in episodes])
    assert [(r.result.e1, r.result.e2) for r in results] == [(ref.e1, ref.e2) for ref in reference]
    # the bag tools read the deployment bag: every message decodes, and info shows its episodes
    check = subprocess.run(['ros2', 'run', 'ebts_ga', 'bag', 'check', str(out)], capture_output=True, text=True)
    assert check.returncode == 0, check.stdout
    info = json.loads(
        subprocess.run(
            ['ros2', 'run', 'ebts_ga', 'bag', 'info', str(out), '--json'], capture_output=True, text=True
        ).stdout
    )
    shown = [(e['episode'], e['e1'], e['e2'], e['stale_frames']) for e in info['deployment']['episodes']]
    assert shown == [(ref.episode, ref.e1, ref.e2, 0) for ref in reference]


def test_the_check_names_the_first_frame_agent_and_bit_that_differ(evolved_tables):
    target = resolve_target(evolved_tables['collective'], 2)
    reference = reference_run(target, [2])
    from nav_msgs.msg import Odometry

    from ebts_ga.ros.convert import yaw_quaternion
    from ebts_msgs.msg import AgentStep, WorldEpisode

    kept = Recorded()
    s = target.params.metres_per_px
    for f, sensed in enumerate(reference[0].frames, start=1):
        for j, name in enumerate(['/robot1', '/robot2']):
            kept.traces[(name, f)] = AgentStep(sensor_bits=[int(b) for b in sensed.bits[j]])
            odom = Odometry()
            (x, y), yaw = sensed.state['robots'][j], float(sensed.state['heading'][j])
            odom.pose.pose.position.x, odom.pose.pose.position.y = x * s, y * s
            q = odom.pose.pose.orientation
            q.x, q.y, q.z, q.w = yaw_quaternion(yaw)
            kept.poses[(name, f)] = odom
        obj = Odometry()
        obj.pose.pose.position.x, obj.pose.pose.position.y = (v * s for v in sensed.state['object'])
        kept.poses[('object', f)] = obj
    episode = WorldEpisode()
    episode.result.e1, episode.result.e2 = reference[0].e1, reference[0].e2
    for name in BEHAVIOURS:
        setattr(episode.result, name, getattr(reference[0].behaviour, name))
    kept.episodes.append(episode)
    names = ['/robot1', '/robot2']
    assert first_difference(target, names, reference, kept) is None
    flipped = list(kept.traces[('/robot2', 40)].sensor_bits)
    flipped[3] ^= 1
    kept.traces[('/robot2', 40)].sensor_bits = flipped
    assert first_difference(target, names, reference, kept) == (
        f"episode 2 frame 40: /robot2 sensor bit photo_left is {flipped[3]}, the evaluator's is {1 - flipped[3]}"
    )


def test_a_runs_bag_filtered_to_its_run_info_and_best_table_is_deployed_as_its_run_directory(tmp_path):
    run_dir, _ = write_run_bag(tmp_path / 'runs', generations=4, population=10)
    filtered = tmp_path / 'filtered'
    cut = subprocess.run(
        ['ros2', 'run', 'ebts_ga', 'bag', 'filter', str(run_dir), str(filtered), '--topics']
        + ['/ebts/run_info', '/ebts/best_table'],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert cut.returncode == 0, cut.stderr
    with AnyReader([run_dir]) as reader:  # the last best table the run recorded, read independently
        tables = [
            reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages() if c.topic == '/ebts/best_table'
        ]
    config = RunConfig.from_dict(json.loads((run_dir / 'run.json').read_text()))
    for bag in (filtered, next(filtered.glob('*.mcap'))):
        target = resolve_target(bag)
        assert list(target.record.table.genome) == list(tables[-1].genome) and len(tables) == 4
        assert target.record.fitness == tables[-1].fitness and target.agents == config.agents
        assert target.params == config.params() and target.record.provenance['generation'] == 3
    with pytest.raises(DeploymentError, match='records no /ebts/best_table'):
        only_info = tmp_path / 'only_info'
        subprocess.run(
            ['ros2', 'run', 'ebts_ga', 'bag', 'filter', str(run_dir), str(only_info), '--topics', '/ebts/run_info'],
            check=True,
            capture_output=True,
            timeout=60,
        )
        resolve_target(only_info)


def test_bad_input_gives_one_line(ros_env, tmp_path, evolved_tables):
    for args, message, status in [
        ([str(tmp_path / 'missing.json')], f'{tmp_path}/missing.json: no such file or directory', 1),  # as in bag
        ([str(evolved_tables['hand']), '--episode', '9'], 'episode must be 0..7', 2),
        ([str(evolved_tables['collective']), '--agents', '9'], 'agents must be 1..8', 2),
    ]:
        result = subprocess.run(
            ['ros2', 'run', 'ebts_sim', 'deploy', *args, '--output-dir', str(tmp_path / 'o')],
            env=ros_env,
            capture_output=True,
            text=True,
            timeout=60,
        )
        assert result.returncode == status and message in one_error_line('deploy', result)


def test_kill_9_of_deploy_leaves_no_process(ros_env, tmp_path, evolved_tables):
    out = tmp_path / 'killed'
    exe = (
        Path(
            subprocess.run(
                ['ros2', 'pkg', 'prefix', 'ebts_sim'], env=ros_env, capture_output=True, text=True
            ).stdout.strip()
        )
        / 'lib'
        / 'ebts_sim'
        / 'deploy'
    )
    proc = subprocess.Popen(
        [str(exe), str(evolved_tables['collective']), '--output-dir', str(out), '--no-progress'],
        env=ros_env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        children = wait_for(
            lambda: len(children_of(proc.pid)) >= 3 and children_of(proc.pid),
            60,
            what='the world and both agents to start',
        )
        time.sleep(1.0)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(10)
        wait_for(lambda: gone(children), 5, what='the children to die with deploy')
    finally:
        if proc.poll() is None:
            proc.kill()


def test_a_run_whose_best_table_says_other_readings_than_its_run_json_is_refused(tmp_path, evolved_tables):
    config = resolve_run_config(task='hand', agents=2, generations=8, seed=3)
    run = tmp_path / 'run'
    run.mkdir()
    (run / 'run.json').write_text(json.dumps(config.to_dict()))
    doc = json.loads(evolved_tables['hand'].read_text())
    (run / 'best_table.json').write_text(json.dumps({**doc, 'readings': {'direction_frame': 'finger'}}))
    assert resolve_target(run).params.readings() == {'direction_frame': 'finger'}
    (run / 'best_table.json').write_text(json.dumps({**doc, 'readings': {'direction_frame': 'world'}}))
    with pytest.raises(DeploymentError, match='evolved under other readings than run.json: direction_frame "world"'):
        resolve_target(run)
