"""Distributed evolution: real coordinator and worker processes over DDS on loopback."""

from __future__ import annotations

import json
import math
import os
import signal
import time

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from mcap.records import Chunk
from mcap.stream_reader import StreamReader
from rosbags.highlevel import AnyReader

from conftest import run_cmd
from ebts_ga.core import COLLECTIVE, load_table
from ebts_ga.core.tasks import BEHAVIOURS
from ebts_msgs.msg import WorkerEvent
from ebts_sim.evaluators import make_evaluator
from support.processes import children_of, gone, wait_for
from support.runs import (
    checkpoint_generation,
    history,
    read_bag,
    reference_history,
    reference_simulations,
    run_budget,
    simulated_by,
    start_coordinator,
    start_worker,
    wait_done,
)
from support.sockets import bound_sockets

DETERMINISTIC_TOPICS = ('/ebts/individuals', '/ebts/best_table')  # the others carry wall times


@pytest.mark.reference(4, 6)
def test_short_run_with_two_local_workers_is_recorded_faithfully(procs, tmp_path):
    coordinator, run_dir = start_coordinator(
        procs, 'coordinator', generations=6, workers=2, seed=4, output_dir=tmp_path / 'runs', run_id='short'
    )
    out = wait_done(procs, coordinator, timeout=run_budget(6))
    assert out.strip().splitlines()[-1] == str(run_dir.resolve())
    assert history(run_dir) == reference_history(4, 6)
    bag = read_bag(run_dir)  # rosbags, not our reader
    stats = bag['/ebts/generation_stats']
    assert [(s.generation, s.best, s.mean, s.worst, s.std, s.evaluations) for s in stats] == history(run_dir)
    individuals = bag['/ebts/individuals']
    assert len(individuals) == 60 and all(i.run_id == 'short' for i in individuals)
    assert [(i.generation, i.index) for i in individuals] == [(g, k) for g in range(6) for k in range(10)]
    assert all(len(i.episodes) == 8 and len(i.bits) == 128 for i in individuals)
    assert all(math.isclose(i.fitness, sum(e.e1 + e.e2 for e in i.episodes)) for i in individuals)
    # each episode's behaviour counts, as the evaluator counts them (the last generation, read by rosbags)
    last = [i for i in individuals if i.generation == 5]
    evaluated = make_evaluator('collective', 2).evaluate([np.array(i.bits, dtype=np.uint8) for i in last])
    recorded = [[[getattr(e, n) for n in BEHAVIOURS] for e in i.episodes] for i in last]
    assert recorded == [
        [[getattr(e.behaviour, n) for n in BEHAVIOURS] for e in r.episodes] for r in evaluated.evaluations
    ]
    table = load_table(run_dir / 'best_table.json', expect=COLLECTIVE)
    last_best = bag['/ebts/best_table'][-1]
    assert ''.join(map(str, last_best.genome)) == table.table.genome_string()
    assert last_best.fitness == table.fitness == history(run_dir)[-1][1]
    run_info = bag['/ebts/run_info'][0]
    assert run_info.run_id == 'short' and json.loads(run_info.ga_params_json)['seed'] == 4
    assert json.loads(run_info.task_params_json)['goal_count'] == 8
    events = bag['/ebts/worker_events']
    # both local workers were started; a 6-generation run may end before the slower one's first heartbeat
    spawned = {e.worker_id for e in events if e.event == WorkerEvent.SPAWNED}
    joined = {e.worker_id for e in events if e.event == WorkerEvent.JOINED}
    assert len(spawned) == 2 and joined and joined <= spawned
    with open(next(run_dir.glob('*.mcap')), 'rb') as f:  # complete file: summary, CRC-checked chunks
        reader = make_reader(f, validate_crcs=True)
        summary = reader.get_summary()
        assert summary is not None and summary.statistics.message_count == sum(len(v) for v in bag.values())
        assert sum(1 for _ in reader.iter_messages()) == summary.statistics.message_count  # CRCs checked
        f.seek(0)
        chunks = [r for r in StreamReader(f, emit_chunks=True).records if isinstance(r, Chunk)]
        assert chunks and all(c.uncompressed_crc != 0 for c in chunks)
        assert len(chunks) >= 6  # flushed at least once per generation
        assert {s.encoding for s in summary.schemas.values()} == {'ros2msg'}
        assert {c.message_encoding for c in summary.channels.values()} == {'cdr'}
    for name in ('best_table.md', 'fitness.png', 'metadata.yaml'):
        assert (run_dir / name).is_file()


@pytest.mark.reference(4, 6)
def test_same_history_with_three_workers(procs, tmp_path):  # with one: the next test
    workers = 3
    for i in range(workers):
        start_worker(procs, f'w{i}')
    coordinator, run_dir = start_coordinator(
        procs,
        'coordinator',
        generations=6,
        workers=0,
        seed=4,
        min_workers=workers,
        output_dir=tmp_path,
        run_id=f'n{workers}',
    )
    wait_done(procs, coordinator, timeout=run_budget(6))
    assert history(run_dir) == reference_history(4, 6)
    used = simulated_by(read_bag(run_dir)['/ebts/individuals'])
    assert used == {f'w{i}' for i in range(workers)}


@pytest.mark.reference(4, 6)
def test_one_worker_gives_the_same_history_and_same_seed_runs_record_byte_identical_messages(procs, tmp_path):
    start_worker(procs, 'w0')
    payloads = []
    for k in range(2):
        coordinator, run_dir = start_coordinator(
            procs, f'c{k}', generations=6, workers=0, seed=4, output_dir=tmp_path / f'out{k}', run_id='same'
        )
        wait_done(procs, coordinator, timeout=run_budget(6))
        assert history(run_dir) == reference_history(4, 6)
        assert simulated_by(read_bag(run_dir)['/ebts/individuals']) == {'w0'}
        with AnyReader([run_dir]) as reader:  # rosbags, not our reader
            payloads.append(
                [(c.topic, bytes(raw)) for c, _, raw in reader.messages() if c.topic in DETERMINISTIC_TOPICS]
            )
        meta = yaml.safe_load((run_dir / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
        hashes = {
            t['topic_metadata']['name']: t['topic_metadata']['type_description_hash']
            for t in meta['topics_with_message_count']
        }
        with open(next(run_dir.glob('*.mcap')), 'rb') as f:
            channels = make_reader(f).get_summary().channels.values()
        assert {c.topic: c.metadata['topic_type_hash'] for c in channels} == hashes
        assert all(h.startswith('RIHS01_') and len(h) == 71 for h in hashes.values())
    assert len(payloads[0]) == 6 * 10 + 6
    assert payloads[0] == payloads[1]  # CDR padding zeroed: no stale bytes of earlier messages


def _kill_when_assigned(ros_env, victim_id, action):
    """A probe that applies ``action`` the first time a request for ``victim_id`` of generation >= 2 appears."""
    from support.ros_probe import Probe

    fired = []

    def on_request(msg):
        if msg.worker_id == victim_id and msg.genomes and msg.genomes[0].generation >= 2 and not fired:
            fired.append(time.monotonic())
            action()

    probe = Probe(int(ros_env['ROS_DOMAIN_ID']), on_request)
    # discovery first: once the probe hears the worker, it will also hear the coordinator's requests
    wait_for(
        lambda: any(w.worker_id == victim_id for w in probe.messages('workers')),
        30,
        what='the probe to hear the workers',
    )
    return probe, fired


@pytest.mark.reference(4, 14)
def test_worker_killed_mid_generation_changes_nothing(procs, ros_env, tmp_path):
    victim = start_worker(procs, 'victim')
    start_worker(procs, 'survivor')
    probe, fired = _kill_when_assigned(ros_env, 'victim', lambda: os.kill(victim.pid, signal.SIGKILL))
    try:
        # long enough that the probe has surely matched the coordinator's requests by generation 2
        coordinator, run_dir = start_coordinator(
            procs, 'coordinator', generations=14, workers=0, seed=4, min_workers=2, output_dir=tmp_path, run_id='kill9'
        )
        wait_done(procs, coordinator, timeout=run_budget(14))
    finally:
        probe.close()
    assert fired and victim.poll() == -signal.SIGKILL
    assert history(run_dir) == reference_history(4, 14)
    events = read_bag(run_dir)['/ebts/worker_events']
    assert any(e.worker_id == 'victim' and e.event == 1 for e in events)  # LOST


@pytest.mark.reference(5, 14)
def test_stopped_worker_is_replaced_and_its_late_answer_ignored(procs, ros_env, tmp_path):
    sleeper = start_worker(procs, 'sleeper')
    start_worker(procs, 'steady')
    probe, fired = _kill_when_assigned(ros_env, 'sleeper', lambda: os.kill(sleeper.pid, signal.SIGSTOP))
    try:
        coordinator, run_dir = start_coordinator(
            procs,
            'coordinator',
            generations=14,
            workers=0,
            seed=5,
            min_workers=2,
            output_dir=tmp_path,
            run_id='sigstop',
        )
        wait_for(lambda: fired, run_budget(2), what='a request for the sleeper')
        time.sleep(2.5)  # beyond the heartbeat timeout: it is lost meanwhile
        os.kill(sleeper.pid, signal.SIGCONT)  # it wakes up and answers its old request
        wait_done(procs, coordinator, timeout=run_budget(14))
    finally:
        probe.close()
    assert history(run_dir) == reference_history(5, 14)
    kinds = [e.event for e in read_bag(run_dir)['/ebts/worker_events'] if e.worker_id == 'sleeper']
    assert 1 in kinds and 2 in kinds and 3 in kinds  # LOST, RETURNED, LATE_RESULT (ignored)
    assert sleeper.poll() is None  # it carries on


@pytest.mark.reference(4, 6)
def test_worker_that_joins_late_gets_the_run_and_work(procs, tmp_path):
    early = start_worker(procs, 'early')
    coordinator, run_dir = start_coordinator(
        procs, 'coordinator', generations=8, workers=0, seed=4, output_dir=tmp_path, run_id='late'
    )
    wait_for(lambda: checkpoint_generation(run_dir) >= 1, run_budget(2), what='generation 1')
    # the run's only worker dies: the rest must come from one that starts after the run began
    # (while both ran, a loaded CI finished the run before the late worker's canaries were done)
    os.kill(early.pid, signal.SIGKILL)
    assert coordinator.poll() is None, 'the run ended before the late worker started'
    start_worker(procs, 'late')  # the RunInfo is latched: it learns the run now
    wait_done(procs, coordinator, timeout=run_budget(8))
    assert history(run_dir)[:6] == reference_history(4, 6)
    bag = read_bag(run_dir)
    assert any(e.worker_id == 'late' and e.event == 0 for e in bag['/ebts/worker_events'])
    # an individual names every worker that simulated some of its episodes (a share mixes genomes)
    assert 'late' in simulated_by(bag['/ebts/individuals'])


@pytest.mark.reference(4, 6)
@pytest.mark.reference(6, 6)
def test_two_runs_on_one_domain_do_not_mix(procs, tmp_path):
    start_worker(procs, 'shared0')
    start_worker(procs, 'shared1')
    a, dir_a = start_coordinator(
        procs, 'coord_a', generations=6, workers=0, seed=4, min_workers=2, output_dir=tmp_path, run_id='A'
    )
    b, dir_b = start_coordinator(
        procs, 'coord_b', generations=6, workers=0, seed=6, min_workers=2, output_dir=tmp_path, run_id='B'
    )
    wait_done(procs, a, timeout=run_budget(12))
    wait_done(procs, b, timeout=run_budget(6))
    assert history(dir_a) == reference_history(4, 6)
    assert history(dir_b) == reference_history(6, 6)
    for run_dir, run_id in ((dir_a, 'A'), (dir_b, 'B')):
        bag = read_bag(run_dir)
        assert {m.run_id for topic in bag.values() for m in topic} == {run_id}


@pytest.mark.reference(5, 6)
def test_resume_after_kill9_of_the_coordinator_equals_an_uninterrupted_run_and_its_local_workers_die_with_it(
    procs, tmp_path
):
    first, run_dir = start_coordinator(
        procs, 'first', generations=6, workers=2, seed=5, output_dir=tmp_path, run_id='resumed'
    )
    wait_for(lambda: checkpoint_generation(run_dir) >= 1, run_budget(2), what='generation 1')
    workers = children_of(first.pid)
    assert len(workers) == 2
    os.kill(first.pid, signal.SIGKILL)
    assert first.wait(10) == -signal.SIGKILL, 'the run ended before the kill'
    wait_for(lambda: gone(workers), 5, what='the local workers to die with their coordinator')
    cut = checkpoint_generation(run_dir)
    # the cut-off bag is readable up to its last complete generation
    from ebts_ga.recording.bag_files import open_bag

    bag_0 = open_bag(next(run_dir.glob('*_0.mcap')))
    stats = [bag_0.decode(m) for m in bag_0.topic_messages('/ebts/generation_stats')]
    assert [s['generation'] for s in stats][: cut + 1] == list(range(cut + 1))
    check = run_cmd(['ros2', 'run', 'ebts_ga', 'bag', 'check', str(run_dir)], env=procs.env)
    assert check.returncode == 3 and 'cut' in check.stdout, check.stdout
    info = json.loads(run_cmd(['ros2', 'run', 'ebts_ga', 'bag', 'info', str(run_dir), '--json'], env=procs.env).stdout)
    assert info['state']['complete'] is False and info['run']['last_generation'] >= cut
    second, _ = start_coordinator(procs, 'second', workers=2, resume=run_dir)
    wait_done(procs, second, timeout=run_budget(6))
    assert history(run_dir) == reference_history(5, 6)
    bag = read_bag(run_dir)
    spawned = [e.worker_id for e in bag['/ebts/worker_events'] if e.event == WorkerEvent.SPAWNED]
    assert len(spawned) == 4 and len(set(spawned)) == 4  # two per session; a resumed run's workers have new ids
    assert [s.generation for s in bag['/ebts/generation_stats']] == list(range(6))  # each exactly once
    # the resumed session refilled the skipping archive from the record: it skips exactly what one session would
    assert [s.simulations for s in bag['/ebts/generation_stats']] == reference_simulations(5, 6)
    assert [(i.generation, i.index) for i in bag['/ebts/individuals']] == [(g, k) for g in range(6) for k in range(10)]
    assert len(list(run_dir.glob('*.mcap'))) == 2
    check = run_cmd(['ros2', 'run', 'ebts_ga', 'bag', 'check', str(run_dir)], env=procs.env)
    assert check.returncode == 0, check.stdout  # both files complete, metadata.yaml true again
    info = json.loads(run_cmd(['ros2', 'run', 'ebts_ga', 'bag', 'info', str(run_dir), '--json'], env=procs.env).stdout)
    assert [f['path'] for f in info['files']] == ['resumed_0.mcap', 'resumed_1.mcap']
    assert info['run']['generations_recorded'] == 6 and info['state'] == {'complete': True}


def test_sigint_leaves_a_complete_mcap_and_every_node_exits_cleanly(procs, tmp_path):
    worker = start_worker(procs, 's0')
    # a local worker too: with two simulating, a generation is recorded once the first has answered the next
    coordinator, run_dir = start_coordinator(
        procs, 'coordinator', generations=2000, workers=1, seed=1, output_dir=tmp_path, run_id='interrupted'
    )
    wait_for(lambda: checkpoint_generation(run_dir) >= 1, run_budget(2), what='generation 1')  # recorded while it runs
    _exit_cleanly_on(procs, (coordinator, worker), signal.SIGINT)
    out = procs.output(coordinator)
    assert 'resume with -p resume:=' in out
    assert 'Traceback' not in (run_dir / 'workers' / 'worker0.log').read_text()
    with open(next(run_dir.glob('*.mcap')), 'rb') as f:
        assert make_reader(f).get_summary() is not None
    bag = read_bag(run_dir)
    assert len(bag['/ebts/generation_stats']) == checkpoint_generation(run_dir) + 1
    assert load_table(run_dir / 'best_table.json').fitness is not None


def _exit_cleanly_on(procs, nodes, signum) -> None:
    """Each node listens on loopback only, and exits 0 without a traceback on ``signum``, one after the other."""
    for proc in nodes:
        assert not [s for s in bound_sockets(proc.pid) if not s.is_loopback]
    for proc in nodes:
        os.kill(proc.pid, signum)
        assert proc.wait(30) == 0, procs.output(proc)[-2000:]
        assert 'Traceback' not in procs.output(proc)


def test_every_node_exits_cleanly_on_sigterm(procs, tmp_path):  # on SIGINT: the test above
    worker = start_worker(procs, 'sig')
    coordinator, run_dir = start_coordinator(
        procs, 'coordinator', generations=2000, workers=1, seed=2, output_dir=tmp_path, run_id='signals'
    )
    wait_for(lambda: checkpoint_generation(run_dir) >= 0, run_budget(1), what='generation 0')
    _exit_cleanly_on(procs, (coordinator, worker), signal.SIGTERM)
    local_log = (run_dir / 'workers' / 'worker0.log').read_text()
    assert 'Traceback' not in local_log
