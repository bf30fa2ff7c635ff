"""A worker keeps heartbeating through a long batch, and takes up run parameters that come meanwhile after it."""

from __future__ import annotations

import numpy as np

from ebts_msgs.msg import Fitness, WorkerStatus
from support.processes import wait_for
from support.requests import request, run_info
from support.ros_probe import Probe
from support.runs import start_worker


def test_heartbeats_flow_while_one_long_batch_is_simulated(procs, ros_env):
    # one batch of 240 genomes (1,920 arenas: seconds, even on a fast machine); the node spun between batches only
    worker = start_worker(procs, 'target', slice_genomes=1000, heartbeat_period=0.25)
    probe = Probe(int(ros_env['ROS_DOMAIN_ID']))
    try:
        probe.pub_run.publish(run_info('long'))
        wait_for(
            lambda: any('long' in w.runs for w in probe.messages('workers')), 30, what='the worker to learn the run'
        )
        genomes = np.random.default_rng(3).integers(0, 2, (240, 128))
        heard = len(probe.messages('workers'))  # a worker is busy while it learns a run, too: only later beats count
        probe.pub_request.publish(request('long', 1, genomes))
        wait_for(
            lambda: any(w.state == WorkerStatus.STATE_BUSY for w in probe.messages('workers')[heard:]),
            30,
            what='a busy heartbeat',
        )
        probe.pub_run.publish(run_info('later'))  # comes while the batch runs
        wait_for(lambda: probe.messages('results'), 120, what='the answer')
        wait_for(
            lambda: any('later' in w.runs for w in probe.messages('workers')),
            30,
            what='the worker to learn the later run',
        )
        beats = list(probe.seen['workers'])
        answered_at = probe.seen['results'][0][0]
    finally:
        probe.close()
    busy = [t for t, w in beats[heard:] if w.state == WorkerStatus.STATE_BUSY]  # the batch's
    assert busy[-1] - busy[0] > 3.0, f'the batch took only {busy[-1] - busy[0]:.2f} s; make it longer'
    gaps = np.diff([t for t, _ in beats if busy[0] <= t <= answered_at])
    assert gaps.max() < 1.5, f'{gaps.max():.2f} s without a heartbeat while simulating'
    learned_at = min(t for t, w in beats if 'later' in w.runs)
    assert learned_at > busy[-1]  # parameters that came during the batch were taken up after it
    assert [f.status for f in probe.messages('results')[0].results] == [Fitness.STATUS_OK] * len(genomes)
    assert worker.poll() is None
