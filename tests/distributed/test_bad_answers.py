"""Answers that do not fit, or that report errors, never end a run and never change its result."""

from __future__ import annotations

import os
import re
import signal

import pytest

from ebts_msgs.msg import WorkerEvent
from support.processes import wait_for
from support.rogue_nodes import MALFORMATIONS, FaultyWorker, Forger, MalformedWorker, Spoiler
from support.runs import (
    checkpoint_generation,
    history,
    read_bag,
    reference_history,
    run_budget,
    start_coordinator,
    start_worker,
    wait_done,
)


def heard(probe, worker_id: str) -> bool:
    return any(w.worker_id == worker_id for w in probe.messages('workers'))


def events_of(run_dir):
    return read_bag(run_dir)['/ebts/worker_events']


@pytest.mark.reference(7, len(MALFORMATIONS) + 3)
def test_malformed_answers_are_rejected_as_events_and_change_nothing(procs, ros_env, tmp_path):
    generations = len(MALFORMATIONS) + 3
    forger = Forger(int(ros_env['ROS_DOMAIN_ID']), rows=32, usage_total=2 * 270 * 8)
    try:
        coordinator, run_dir = start_coordinator(
            procs, 'coordinator', generations=generations, workers=0, seed=7, output_dir=tmp_path, run_id='forged'
        )
        # work starts only once a worker joins: by then the forger must hear every request
        wait_for(forger.hears_a_coordinator, 30, what='the forger to match the coordinator')
        start_worker(procs, 'honest')
        out = wait_done(procs, coordinator, timeout=run_budget(generations))
    finally:
        forger.close()
    assert set(forger.sent) == set(MALFORMATIONS) and forger.duplicated is not None
    assert history(run_dir) == reference_history(7, generations)
    events = events_of(run_dir)
    for kind, answer in forger.sent.items():
        said = MALFORMATIONS[kind][1]
        about = re.compile(rf'request {answer.request_id}\b')
        matching = [e for e in events if e.event == WorkerEvent.MALFORMED and about.search(e.detail)]
        assert len(matching) == 1 and said in matching[0].detail, (kind, [e.detail for e in events])
    duplicate = [e for e in events if f'request {forger.duplicated.request_id} ' in e.detail]
    assert [(e.event, 'duplicate' in e.detail) for e in duplicate] == [(WorkerEvent.LATE_RESULT, True)]
    individuals = read_bag(run_dir)['/ebts/individuals']
    assert len(individuals) == 10 * generations and {i.worker_id for i in individuals} == {'honest'}
    assert 'Traceback' not in out


@pytest.mark.reference(7, 3)
def test_a_stranger_that_answers_every_request_first_with_a_malformed_answer_cannot_stop_or_change_the_run(
    procs, ros_env, tmp_path
):
    spoiler = Spoiler(int(ros_env['ROS_DOMAIN_ID']), rows=32, usage_total=2 * 270 * 8)
    try:
        coordinator, run_dir = start_coordinator(
            procs, 'coordinator', generations=3, workers=0, seed=7, output_dir=tmp_path, run_id='spoiled'
        )
        wait_for(spoiler.hears_a_coordinator, 30, what='the spoiler to match the coordinator')
        start_worker(procs, 'honest')
        out = wait_done(procs, coordinator, timeout=run_budget(3))
    finally:
        spoiler.close()
    assert history(run_dir) == reference_history(7, 3)
    # every request was spoiled, nearly always before its answer (3 malformed answers to one genome stopped a run)
    spoiled = {a.request_id for a in spoiler.sent}
    events = events_of(run_dir)
    told = {int(m.group(1)) for e in events if (m := re.search(r'request (\d+)', e.detail))}
    malformed = {
        int(re.search(r'request (\d+)', e.detail).group(1)) for e in events if e.event == WorkerEvent.MALFORMED
    }
    assert spoiled <= told and len(malformed) >= 3, (len(spoiled), len(malformed))
    assert {i.worker_id for i in read_bag(run_dir)['/ebts/individuals']} == {'honest'}
    assert 'Traceback' not in out


@pytest.mark.reference(8, 2)
def test_a_worker_that_answers_only_malformed_loses_its_requests_at_their_timeout(procs, ros_env, tmp_path):
    start_worker(procs, 'honest')
    broken = MalformedWorker(int(ros_env['ROS_DOMAIN_ID']), rows=32, usage_total=2 * 270 * 8)
    try:
        coordinator, run_dir = start_coordinator(
            procs,
            'coordinator',
            generations=2,
            workers=0,
            seed=8,
            min_workers=2,
            request_timeout=2.0,
            output_dir=tmp_path,
            run_id='broken',
        )
        wait_done(procs, coordinator, timeout=run_budget(2) + 30)
    finally:
        broken.close()
    assert broken.answered >= 1
    assert history(run_dir) == reference_history(8, 2)
    events = [e for e in events_of(run_dir) if e.worker_id == 'broken']
    assert sum(e.event == WorkerEvent.MALFORMED for e in events) == broken.answered
    assert any(e.event == WorkerEvent.LOST and 'unanswered; re-assigned' in e.detail for e in events)
    assert {i.worker_id for i in read_bag(run_dir)['/ebts/individuals']} == {'honest'}


@pytest.mark.reference(8, 6)
def test_error_answers_are_retried_on_another_worker_at_once(procs, ros_env, tmp_path):
    start_worker(procs, 'honest')
    faulty = FaultyWorker(int(ros_env['ROS_DOMAIN_ID']))
    try:
        # request_timeout of 600 s: only an at-once re-assignment finishes in time
        coordinator, run_dir = start_coordinator(
            procs, 'coordinator', generations=6, workers=0, seed=8, min_workers=2, output_dir=tmp_path, run_id='errors'
        )
        wait_done(procs, coordinator, timeout=run_budget(6))
    finally:
        faulty.close()
    answers = faulty.messages('answers')
    statuses = {f.status for a in answers for f in a.results}
    assert len(statuses) == 4, statuses  # every error status was sent, and retried
    assert history(run_dir) == reference_history(8, 6)
    retried = [e for e in events_of(run_dir) if e.event == WorkerEvent.ERROR_RESULT]
    assert len(retried) == sum(len(a.results) for a in answers)
    assert all(e.worker_id == 'faulty' and 'retried' in e.detail for e in retried)
    individuals = read_bag(run_dir)['/ebts/individuals']
    assert {i.worker_id for i in individuals} == {'honest'}


@pytest.mark.reference(9, 8)
def test_a_genome_no_worker_can_evaluate_stops_the_run_resumably(procs, ros_env, tmp_path):
    max_attempts = 4
    honest = start_worker(procs, 'honest')
    faulty = FaultyWorker(int(ros_env['ROS_DOMAIN_ID']))
    try:
        coordinator, run_dir = start_coordinator(
            procs,
            'coordinator',
            generations=8,
            workers=0,
            seed=9,
            min_workers=2,
            max_attempts=max_attempts,
            output_dir=tmp_path,
            run_id='stuck',
        )
        wait_for(lambda: checkpoint_generation(run_dir) >= 2, run_budget(3), what='generation 2')
        os.kill(honest.pid, signal.SIGKILL)  # only the faulty worker is left
        wait_for(lambda: coordinator.poll() is not None, 30, what='the coordinator to give up')
    finally:
        faulty.close()
    out = procs.output(coordinator)
    assert coordinator.returncode == 4, out[-2000:]
    line = out.strip().splitlines()[-1]
    assert line.startswith('coordinator: error: genome ') and f'failed {max_attempts} times' in line, line
    assert line.count('faulty: ') == max_attempts and f'resume with -p resume:={run_dir}' in line, line
    assert 'Traceback' not in out
    stopped_at = checkpoint_generation(run_dir)
    assert 2 <= stopped_at < 7
    start_worker(procs, 'rescuer')
    resumed, _ = start_coordinator(procs, 'resumed', resume=run_dir, workers=0)
    wait_done(procs, resumed, timeout=run_budget(8))
    assert history(run_dir) == reference_history(9, 8)
