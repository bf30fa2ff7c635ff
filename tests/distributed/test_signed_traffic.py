"""Signed traffic (auth_key_file): a forger without the key changes nothing; a worker with another key gets no work."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from conftest import run_cmd
from ebts_msgs.msg import WorkerEvent
from support.processes import wait_for
from support.rogue_nodes import FORGED_FITNESS, KeylessForger
from support.runs import (
    history,
    read_bag,
    reference_history,
    run_budget,
    simulated_by,
    start_coordinator,
    start_worker,
    wait_done,
)


def make_key(ros_env, path: Path) -> Path:
    done = run_cmd(['ros2', 'run', 'ebts_ga', 'keygen', str(path)], env=ros_env)
    assert done.returncode == 0, done.stderr
    return path


@pytest.mark.reference(11, 5)
def test_a_forger_without_the_key_changes_nothing_and_every_forgery_is_an_event(procs, ros_env, tmp_path):
    key = make_key(ros_env, tmp_path / 'run.key')
    generations = 5
    forger = KeylessForger(int(ros_env['ROS_DOMAIN_ID']), rows=32, usage_total=2 * 270 * 8, own_key=bytes(32))
    try:
        # the forger must hear the honest answers (to move and replay them) from the first one on
        start_worker(procs, 'honest', auth_key_file=key)
        wait_for(forger.hears_a_worker, 30, what='the forger to match the worker')
        coordinator, run_dir = start_coordinator(
            procs,
            'coordinator',
            generations=generations,
            workers=0,
            seed=11,
            output_dir=tmp_path,
            run_id='signed',
            auth_key_file=key,
            min_workers=2,  # no second worker comes: work starts after worker_wait, when the forger hears requests
            worker_wait=10.0,
        )
        wait_for(forger.hears_a_coordinator, 30, what='the forger to match the coordinator')
        out = wait_done(procs, coordinator, timeout=run_budget(generations) + 10)
    finally:
        forger.close()
    assert history(run_dir) == reference_history(11, generations)
    bag = read_bag(run_dir)
    individuals = bag['/ebts/individuals']
    assert len(individuals) == 10 * generations and {i.worker_id for i in individuals} == {'honest'}
    assert FORGED_FITNESS not in {i.fitness for i in individuals}
    events = bag['/ebts/worker_events']
    forged_events = [e for e in events if e.event == WorkerEvent.FORGED]
    unsigned = [a for a in forger.forged if len(a.signature) == 0]
    moved = [a for a in forger.forged if len(a.signature) and a.eval_seconds > 0]
    assert unsigned and moved and len(forger.forged) > len(unsigned) + len(moved)  # all three kinds were sent
    for answer in forger.forged:  # each forgery is one event, saying why
        why = 'unsigned' if len(answer.signature) == 0 else 'not signed with the run key'
        detail = f'result for request {answer.request_id} {why}; ignored'
        assert [e.detail for e in forged_events].count(detail) >= 1, (detail, [e.detail for e in forged_events][:5])
    assert len(forged_events) == len(forger.forged)
    replayed = forger.replayed
    assert replayed is not None
    about = [  # the forgeries made for that request aside
        e for e in events if re.search(rf'request {replayed.request_id}\b', e.detail) and e.event != WorkerEvent.FORGED
    ]
    assert [(e.event, 'duplicate' in e.detail) for e in about] == [(WorkerEvent.LATE_RESULT, True)]
    assert bag['/ebts/run_info'][0].signature.size == 32  # the record shows the run was signed
    info = run_cmd(['ros2', 'run', 'ebts_ga', 'bag', 'info', str(run_dir)], env=ros_env).stdout
    assert 'Traffic:           signed with a run key' in info
    assert 'Traceback' not in out


@pytest.mark.reference(12, 4)
def test_a_worker_with_another_key_is_never_given_work_and_the_coordinator_says_why_once(procs, ros_env, tmp_path):
    key = make_key(ros_env, tmp_path / 'run.key')
    other = make_key(ros_env, tmp_path / 'other.key')
    stranger = start_worker(procs, 'stranger', auth_key_file=other)
    start_worker(procs, 'member', auth_key_file=key)
    # min_workers 2: the run waits for a second member, which starts once the stranger has heard the run
    coordinator, run_dir = start_coordinator(
        procs,
        'coordinator',
        generations=4,
        workers=0,
        seed=12,
        output_dir=tmp_path,
        run_id='k',
        auth_key_file=key,
        min_workers=2,
        worker_wait=60.0,
    )
    said = "run k: run parameters not signed with the run key (this worker's key); ignored"
    wait_for(lambda: said in procs.output(stranger), 30, what='the stranger to refuse the run')
    start_worker(procs, 'member2', auth_key_file=key)
    out = wait_done(procs, coordinator, timeout=run_budget(4))
    assert history(run_dir) == reference_history(12, 4)
    bag = read_bag(run_dir)
    assert simulated_by(bag['/ebts/individuals']) == {'member', 'member2'}
    about_stranger = [(e.event, e.detail) for e in bag['/ebts/worker_events'] if e.worker_id == 'stranger']
    assert about_stranger == [(WorkerEvent.FORGED, 'its heartbeats are not signed with the run key; it gets no work')]
    assert len(re.findall(r'worker stranger: its heartbeats are not signed with the run key', out)) == 1


@pytest.mark.reference(13, 3)
def test_an_unsigned_worker_is_refused_by_a_signed_run_and_a_keyed_worker_ignores_an_unsigned_run(
    procs, ros_env, tmp_path
):
    key = make_key(ros_env, tmp_path / 'run.key')
    start_worker(procs, 'keyless')
    keyed = start_worker(procs, 'keyed', auth_key_file=key)
    signed, signed_dir = start_coordinator(
        procs, 'signed', generations=3, workers=0, seed=13, output_dir=tmp_path, run_id='signed', auth_key_file=key
    )
    unsigned, unsigned_dir = start_coordinator(  # waits for a second keyless worker, started once the keyed one
        procs,  # has heard (and ignored) the run
        'unsigned',
        generations=3,
        workers=0,
        seed=13,
        output_dir=tmp_path,
        run_id='unsigned',
        min_workers=2,
        worker_wait=60.0,
    )
    wait_for(lambda: 'run unsigned: run parameters unsigned' in procs.output(keyed), 30, what='the keyed worker')
    start_worker(procs, 'keyless2')
    wait_done(procs, signed, timeout=run_budget(3))
    wait_done(procs, unsigned, timeout=run_budget(3))
    assert history(signed_dir) == history(unsigned_dir) == reference_history(13, 3)
    assert {i.worker_id for i in read_bag(signed_dir)['/ebts/individuals']} == {'keyed'}
    assert simulated_by(read_bag(unsigned_dir)['/ebts/individuals']) == {'keyless', 'keyless2'}


def test_without_the_loopback_profile_a_coordinator_warns_unless_it_has_a_key(ros_env, tmp_path):
    key = make_key(ros_env, tmp_path / 'run.key')
    env = {k: v for k, v in ros_env.items() if k != 'FASTRTPS_DEFAULT_PROFILES_FILE'}
    env['EBTS_DDS_PEERS'] = '127.0.0.1'  # a unicast profile: other hosts could be peers
    said = {}
    for name, extra in (('unsigned', []), ('signed', ['-p', f'auth_key_file:={key}'])):
        done = run_cmd(
            ['ros2', 'run', 'ebts_ga', 'coordinator', '--ros-args', '-p', 'workers:=0', '-p', 'worker_wait:=1.0']
            + ['-p', f'output_dir:={tmp_path / name}', *extra],
            env=env,
            timeout=60,
        )
        assert done.returncode == 3, done.stderr  # no worker came
        said[name] = 'the loopback-only DDS profile is off and no auth_key_file is set' in done.stderr
    assert said == {'unsigned': True, 'signed': False}
