"""The hand task runs through coordinator and workers into the record, like the collective task."""

from __future__ import annotations

import json

import pytest

from ebts_ga.core import HAND, load_table
from support.runs import history, read_bag, reference_history, run_budget, start_coordinator, wait_done


@pytest.mark.reference(3, 4, task='hand')
def test_hand_run_over_ros_matches_the_in_process_run(procs, tmp_path):
    coordinator, run_dir = start_coordinator(
        procs,
        'coordinator',
        task='hand',
        agents=2,
        generations=4,
        workers=2,
        seed=3,
        output_dir=tmp_path,
        run_id='hand',
    )
    wait_done(procs, coordinator, timeout=run_budget(4))
    assert history(run_dir) == reference_history(3, 4, task='hand')
    bag = read_bag(run_dir)
    info = bag['/ebts/run_info'][0]
    assert info.task == 'hand' and info.genome_length == 256
    assert json.loads(info.ga_params_json)['mutation_rate'] == 0.1  # the hand's paper Pm
    assert json.loads(info.task_params_json)['scoring']['k2'] == 1600.0
    individuals = bag['/ebts/individuals']
    assert len(individuals) == 40 and all(len(i.bits) == 256 and len(i.row_usage) == 64 for i in individuals)
    table = load_table(run_dir / 'best_table.json', expect=HAND)
    assert table.fitness == history(run_dir)[-1][1]
