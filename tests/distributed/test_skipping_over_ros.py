"""Evaluation skipping over ROS: the same history as simulating everything, and the reused episodes marked."""

from __future__ import annotations

import json

import numpy as np
import pytest

from conftest import run_cmd
from ebts_ga.core.tasks import BEHAVIOURS
from support.runs import history, read_bag, reference_history, run_budget, start_coordinator, wait_done


@pytest.mark.reference(5, 12)
def test_skipping_on_and_off_give_the_same_history_and_reused_episodes_name_their_source(procs, ros_env, tmp_path):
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
    reused = [(i, e) for i in individuals for e in i.episodes if e.reused]
    assert reused and not any(e.reused for i in bags['simulating']['/ebts/individuals'] for e in i.episodes)
    fields = ('e1', 'e2', 'delivery_frame', 'final_distance', *BEHAVIOURS)
    for i, e in reused:  # the source episode was simulated earlier and agrees on every row it used
        source = by_place[e.reused_generation, e.reused_index]
        simulated = source.episodes[e.episode]
        assert not simulated.reused and source.generation < i.generation
        used = np.asarray(simulated.row_usage) > 0
        rows = len(simulated.row_usage)
        assert (np.asarray(i.bits).reshape(rows, -1)[used] == np.asarray(source.bits).reshape(rows, -1)[used]).all()
        assert [getattr(e, f) for f in fields] == [getattr(simulated, f) for f in fields]
        assert list(e.row_usage) == list(simulated.row_usage)
    whole = [i for i in individuals if all(e.reused for e in i.episodes)]
    partly = [i for i in individuals if any(e.reused for e in i.episodes) and not all(e.reused for e in i.episodes)]
    assert whole and partly  # whole genomes and single episodes were skipped
    assert [i for i in individuals if i.reused] == whole
    assert all(
        (i.reused_generation, i.reused_index) == (i.episodes[0].reused_generation, i.episodes[0].reused_index)
        for i in whole
    )
    stats = {n: b['/ebts/generation_stats'][-1] for n, b in bags.items()}
    assert stats['simulating'].simulations == stats['simulating'].evaluations == 10 * generations
    assert stats['simulating'].simulated_episodes == 8 * 10 * generations
    assert stats['skipping'].simulations == 10 * generations - len(whole)
    assert stats['skipping'].simulated_episodes == 8 * 10 * generations - len(reused)
    info = json.loads(
        run_cmd(['ros2', 'run', 'ebts_ga', 'bag', 'info', str(runs['skipping']), '--json'], env=ros_env).stdout
    )
    assert (info['run']['evaluations'], info['run']['simulations'], info['run']['simulated_episodes']) == (
        10 * generations,
        10 * generations - len(whole),
        8 * 10 * generations - len(reused),
    )
