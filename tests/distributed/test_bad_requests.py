"""A worker answers malformed requests with error statuses, and keeps working."""

from __future__ import annotations

import math

import numpy as np

from ebts_msgs.msg import Fitness
from support.processes import wait_for
from support.requests import request, run_info
from support.ros_probe import Probe
from support.runs import start_worker


def test_malformed_genomes_get_error_statuses_and_no_crash(procs, ros_env):
    worker = start_worker(procs, 'target')
    probe = Probe(int(ros_env['ROS_DOMAIN_ID']))
    try:
        probe.pub_run.publish(run_info('fake'))
        probe.pub_run.publish(run_info('juggle', task='juggling'))
        probe.pub_run.publish(run_info('broken', params='{"robot_radius": "big"}'))
        wait_for(
            lambda: any({'fake'} <= set(w.runs) for w in probe.messages('workers')),
            30,
            what='the worker to learn the fake run',
        )
        good = np.random.default_rng(0).integers(0, 2, 128)
        cases = {
            1: ('fake', [np.zeros(64, dtype=int)]),  # wrong length
            2: ('fake', [np.full(128, 2)]),  # non-binary
            3: ('nobody', [good]),  # unknown run
            4: ('juggle', [good]),  # unknown task
            5: ('broken', [good]),  # bad task parameters
            6: ('fake', [good, np.zeros(3, dtype=int)]),  # one good, one bad
            7: ('fake', [good], [5, 2]),  # episodes out of order
            8: ('fake', [good], [8]),  # no such episode
            9: ('fake', [good], [2, 5]),  # two episodes only
        }
        for rid, (run, genomes, *episodes) in cases.items():
            probe.pub_request.publish(request(run, rid, genomes, *episodes))
        wait_for(
            lambda: {r.request_id for r in probe.messages('results')} >= set(cases), 60, what='answers to every request'
        )
    finally:
        probe.close()
    answers = {r.request_id: r for r in probe.messages('results')}
    statuses = {rid: [f.status for f in answers[rid].results] for rid in cases}
    assert statuses == {
        1: [Fitness.STATUS_BAD_GENOME],
        2: [Fitness.STATUS_BAD_GENOME],
        3: [Fitness.STATUS_UNKNOWN_RUN],
        4: [Fitness.STATUS_UNKNOWN_TASK],
        5: [Fitness.STATUS_UNKNOWN_TASK],
        6: [Fitness.STATUS_OK, Fitness.STATUS_BAD_GENOME],
        7: [Fitness.STATUS_BAD_GENOME],
        8: [Fitness.STATUS_BAD_GENOME],
        9: [Fitness.STATUS_OK],
    }
    assert answers[7].results[0].error == 'episodes [5, 2] are not ascending distinct episodes of 0..7'
    assert 'episodes [8]' in answers[8].results[0].error
    assert '64 bits' in answers[1].results[0].error and 'juggling' in answers[4].results[0].error
    assert all(math.isnan(f.fitness) for rid in (1, 2, 3, 4, 5, 7, 8) for f in answers[rid].results)
    from ebts_sim.collective import CollectiveEvaluator

    want = CollectiveEvaluator(2).evaluate([good]).evaluations[0]
    got = answers[6].results[0]
    assert got.fitness == want.fitness and [e.e1 for e in got.episodes] == [e.e1 for e in want.episodes]
    assert len(got.row_usage) == 32 and sum(got.row_usage) == 2 * 270 * 8
    assert [sum(e.row_usage) for e in got.episodes] == [2 * 270] * 8
    part = answers[9].results[0]  # the same episodes as in the whole evaluation, and only those
    assert [e.episode for e in part.episodes] == [2, 5]
    assert [(e.e1, e.e2, list(e.row_usage)) for e in part.episodes] == [
        (e.e1, e.e2, list(e.row_usage)) for e in (got.episodes[2], got.episodes[5])
    ]
    two, five = got.episodes[2], got.episodes[5]
    assert part.fitness == (two.e1 + two.e2) + (five.e1 + five.e2)  # a worker adds E1 + E2 episode by episode
    assert worker.poll() is None


def test_a_request_that_fails_outside_the_simulation_is_still_answered(ros_env):
    """Whatever goes wrong while a request is handled, the coordinator gets an answer it can re-assign at once."""
    import threading

    import rclpy

    from ebts_sim.nodes.worker import Worker

    domain = int(ros_env['ROS_DOMAIN_ID'])
    probe = Probe(domain)
    rclpy.init(domain_id=domain)
    try:
        worker = Worker(threading.Event())

        def broken(request):
            raise RuntimeError('out of order')

        worker.evaluate = broken  # a fault outside the per-genome path
        worker.jobs.append(request('any', 77, [np.zeros(128, dtype=int)] * 2))
        wait_for(lambda: worker.pub_results.get_subscription_count() > 0, 10, what='the probe to be matched')
        assert worker.work_one()
        wait_for(lambda: probe.messages('results'), 10, what='an answer')
        worker.destroy_node()
    finally:
        probe.close()
        rclpy.try_shutdown()
    [answer] = probe.messages('results')
    assert answer.request_id == 77 and answer.worker_id == worker.worker_id
    assert [(f.status, f.index) for f in answer.results] == [(Fitness.STATUS_FAILED, 0), (Fitness.STATUS_FAILED, 1)]
    assert all("worker error: RuntimeError('out of order')" == f.error for f in answer.results)
