"""Physics fingerprints refuse a worker whose physics differs; verify_fraction catches a worker that lies."""

from __future__ import annotations

import json
import re

import pytest

from conftest import run_cmd
from ebts_msgs.msg import WorkerEvent
from support.processes import wait_for
from support.rogue_nodes import LyingWorker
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

FAILED_STATUS = 4


@pytest.mark.reference(21, 4)
def test_a_worker_with_other_physics_is_refused_and_the_history_stays_identical(procs, ros_env, tmp_path):
    start_worker(procs, 'same')
    # min_workers 2: work waits (worker_wait) for a second worker, which comes but is refused
    coordinator, run_dir = start_coordinator(
        procs,
        'coordinator',
        generations=4,
        workers=0,
        seed=21,
        output_dir=tmp_path,
        run_id='fp',
        min_workers=2,
        worker_wait=10.0,
    )
    wait_for(lambda: 'physics fingerprint of the run' in procs.output(coordinator), 60, what='a fingerprint')
    # the same task, one parameter 0.02 % off: as a host whose floating point differs would be
    start_worker(procs, 'odd', task_params_override="'{\"object_mass\": 0.5001}'")
    out = wait_done(procs, coordinator, timeout=run_budget(4))
    assert history(run_dir) == reference_history(21, 4)
    bag = read_bag(run_dir)
    assert {i.worker_id for i in bag['/ebts/individuals']} == {'same'}
    events = bag['/ebts/worker_events']
    adopted = [e for e in events if e.event == WorkerEvent.PHYSICS]
    assert [e.worker_id for e in adopted] == ['same']
    run_print = adopted[0].detail
    assert json.loads((run_dir / 'physics.json').read_text())['fingerprint'] == run_print
    refused = [e for e in events if e.event == WorkerEvent.REFUSED]
    assert [e.worker_id for e in refused] == ['odd']
    named = re.fullmatch(
        r"its physics fingerprint (.+) differs from the run's (.+); it gets no work", refused[0].detail
    )
    assert named is not None and named[2] == run_print and named[1] != run_print
    assert f'worker odd: {refused[0].detail}' in out
    shown = json.loads(run_cmd(['ros2', 'run', 'ebts_ga', 'bag', 'info', str(run_dir), '--json'], env=ros_env).stdout)
    assert (shown['run']['physics'], shown['run']['signed']) == (run_print, False)
    assert shown['run']['workers']['odd'] == {'REFUSED': 1}


@pytest.mark.reference(22, 4)
def test_verified_evaluations_are_identical_on_two_workers_and_the_history_is_unchanged(procs, ros_env, tmp_path):
    start_worker(procs, 'w1')
    start_worker(procs, 'w2')
    coordinator, run_dir = start_coordinator(
        procs, 'coordinator', generations=4, workers=0, seed=22, output_dir=tmp_path, run_id='v', verify_fraction=0.5
    )
    out = wait_done(procs, coordinator, timeout=2 * run_budget(4))
    assert history(run_dir) == reference_history(22, 4)
    bag = read_bag(run_dir)
    assert len(bag['/ebts/individuals']) == 40  # each genome recorded once, checked or not
    checked = int(re.search(r'(\d+) evaluations repeated on a second worker: all identical', out)[1])
    simulated = bag['/ebts/generation_stats'][-1].simulated_episodes
    assert 0.3 * simulated <= checked <= 0.7 * simulated  # about half of the episodes simulated


def test_a_worker_that_makes_up_results_stops_a_verified_run_with_both_results_shown(procs, ros_env, tmp_path):
    start_worker(procs, 'honest')
    liar = LyingWorker(int(ros_env['ROS_DOMAIN_ID']), rows=32, usage_total=2 * 270 * 8)
    try:
        coordinator, run_dir = start_coordinator(
            procs, 'coordinator', generations=4, workers=0, seed=23, output_dir=tmp_path, run_id='l', verify_fraction=1
        )
        wait_for(lambda: coordinator.poll() is not None, run_budget(4), what='the coordinator to stop')
    finally:
        liar.close()
    out = procs.output(coordinator)
    assert coordinator.returncode == FAILED_STATUS, out[-2000:]
    assert liar.answered >= 1
    line = next(x for x in out.splitlines() if 'evaluated differently' in x)
    shown = re.search(r'worker (\w+) gave E1 \+ E2 = (\S+), worker (\w+) gave (\S+) \(', line)
    assert shown is not None and {shown[1], shown[3]} == {'honest', 'liar'}, line
    made_up = shown[2] if shown[1] == 'liar' else shown[4]
    assert float(made_up) == 1.0  # plausible_result's episode
    assert 'liar' not in simulated_by(read_bag(run_dir).get('/ebts/individuals', []))
