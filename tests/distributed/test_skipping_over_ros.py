"""Evaluation skipping over ROS: the same history as simulating everything, and the reused individuals marked."""

from __future__ import annotations

import json

import numpy as np

from conftest import run_cmd
from support.runs import history, read_bag, reference_history, run_budget, start_coordinator, wait_done


def test_skipping_on_and_off_give_the_same_history_and_reused_individuals_name_their_source(procs, ros_env, tmp_path):
    generations = 12
    runs = {}
    for skip in (True, False):
        name = 'skipping' if skip else 'simulating'
        coordinator, run_dir = start_coordinator(
            procs,
            name,
            generations=generations,
            workers=2,
            seed=5,
            output_dir=tmp_path,
            run_id=name,
            skip_evaluations=skip,
        )
        wait_done(procs, coordinator, timeout=run_budget(generations))
        runs[name] = run_dir
    assert history(runs['skipping']) == history(runs['simulating']) == reference_history(5, generations)
    bags = {name: read_bag(d) for name, d in runs.items()}
    fitness = {n: [(i.generation, i.index, i.fitness) for i in b['/ebts/individuals']] for n, b in bags.items()}
    assert fitness['skipping'] == fitness['simulating']  # every fitness, not just the statistics
    individuals = bags['skipping']['/ebts/individuals']
    by_place = {(i.generation, i.index): i for i in individuals}
    reused = [i for i in individuals if i.reused]
    assert reused and not any(i.reused for i in bags['simulating']['/ebts/individuals'])
    for i in reused:  # the source was simulated earlier and agrees on every row it used
        source = by_place[i.reused_generation, i.reused_index]
        assert not source.reused and source.generation < i.generation
        used = np.asarray(source.row_usage) > 0
        rows = len(source.row_usage)
        assert (np.asarray(i.bits).reshape(rows, -1)[used] == np.asarray(source.bits).reshape(rows, -1)[used]).all()
        assert (i.fitness, list(i.row_usage)) == (source.fitness, list(source.row_usage))
    stats = {n: b['/ebts/generation_stats'][-1] for n, b in bags.items()}
    assert stats['simulating'].simulations == stats['simulating'].evaluations == 10 * generations
    assert stats['skipping'].simulations == 10 * generations - len(reused)
    info = json.loads(
        run_cmd(['ros2', 'run', 'ebts_ga', 'bag', 'info', str(runs['skipping']), '--json'], env=ros_env).stdout
    )
    assert (info['run']['evaluations'], info['run']['simulations']) == (
        10 * generations,
        10 * generations - len(reused),
    )
