"""Shares that follow the workers' speed, over ROS: a worker slowed by busy loops on its core gets less."""

from __future__ import annotations

import os
import sys
from collections import Counter

import pytest

from ebts_ga.child_processes import on_core
from support.processes import wait_for
from support.ros_probe import Probe
from support.runs import history, reference_history, run_budget, start_coordinator, start_worker, wait_done

GENERATIONS = 10
SEED = 3
BUSY_LOOPS = 3


@pytest.mark.reference(SEED, GENERATIONS)
def test_a_worker_slowed_by_busy_loops_on_its_core_gets_a_smaller_share_and_the_result_is_the_same(
    procs, ros_env, tmp_path
):
    cores = sorted(os.sched_getaffinity(0))[:2]
    assert len(cores) == 2, 'this test pins each worker to a core of its own'
    start_worker(procs, 'fast', core=cores[0])
    start_worker(procs, 'slowed', core=cores[1])
    # three busy loops leave the slowed worker about a quarter of its core: a margin that holds when the fast
    # worker's core is loaded by the coordinator and the reference runs (with one loop, the slowed worker had
    # 0.42 and 0.55 of the episodes in loaded CI runs of stops 39 and 40; with three, 0.17 on a quiet machine)
    busy = [
        procs.start([sys.executable, '-c', 'while True: pass'], f'busy{loop}', preexec_fn=on_core(cores[1]))
        for loop in range(BUSY_LOOPS)
    ]
    probe = Probe(int(ros_env['ROS_DOMAIN_ID']))
    try:  # once the probe hears both workers, it hears the coordinator's requests too
        wait_for(lambda: {w.worker_id for w in probe.messages('workers')} >= {'fast', 'slowed'}, 30, what='workers')
        coordinator, run_dir = start_coordinator(
            procs,
            'coordinator',
            generations=GENERATIONS,
            workers=0,
            min_workers=2,
            seed=SEED,
            skip_evaluations=False,
            output_dir=tmp_path,
            run_id='slowed',
        )
        wait_done(procs, coordinator, timeout=run_budget(GENERATIONS))
    finally:
        probe.close()
        for loop in busy:  # the slowed worker has its core back at teardown (in the suite it used all 10 s of stop_all)
            loop.kill()
            loop.wait()
    episodes: Counter[str] = Counter()
    for request in probe.messages('requests'):  # from generation 2 on: the first answers have set the rates
        if request.genomes and request.genomes[0].generation >= 2:
            episodes[request.worker_id] += sum(len(g.episodes) for g in request.genomes)
    assert sum(episodes.values()) == 80 * (GENERATIONS - 2)  # every episode once (none failed)
    # equal shares would be a half
    assert episodes['slowed'] < 0.45 * sum(episodes.values()), episodes
    assert history(run_dir) == reference_history(SEED, GENERATIONS)  # who simulates what changes no result
