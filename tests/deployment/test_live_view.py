"""Live view: an agent following /ebts/best_table drives a realtime world while an evolution runs."""

from __future__ import annotations

import re

from support.processes import wait_for
from support.runs import history, run_budget, start_coordinator, wait_done


def test_an_agent_follows_the_best_table_of_a_running_evolution(procs, tmp_path):
    world = procs.start(
        [
            'ros2',
            'run',
            'ebts_sim',
            'world',
            '--ros-args',
            '-p',
            'agents:=2',
            '-p',
            'mode:=realtime',
            '-p',
            'rate:=20.0',
            '-p',
            'frames:=0',
            '-p',
            'markers:=false',
        ],
        'world',
    )
    agents = [
        procs.start(
            [
                'ros2',
                'run',
                'ebts_ga',
                'agent',
                '--ros-args',
                '-r',
                f'__ns:=/robot{i}',
                '-p',
                'table_topic:=/ebts/best_table',
                '-p',
                'task:=collective',
                '-p',
                'sensor_qos:=sensor_data',
            ],
            f'agent{i}',
        )
        for i in (1, 2)
    ]
    coordinator, run_dir = start_coordinator(
        procs, 'coordinator', generations=8, workers=1, seed=4, output_dir=tmp_path, run_id='live'
    )
    wait_done(procs, coordinator, timeout=run_budget(8))
    best = [row[1] for row in history(run_dir)]
    # a new best table is latched when (and only when) a strictly better genome took the lead
    changes = [0] + [g for g in range(1, len(best)) if best[g] > best[g - 1]]
    pattern = re.compile(r"table from /ebts/best_table: run 'live', generation (\d+)")
    wait_for(
        lambda: len(pattern.findall(procs.output(agents[0]))) >= len(changes),
        30,
        what='every new best table to reach the agent',
    )
    for agent in agents:
        assert [int(g) for g in pattern.findall(procs.output(agent))] == changes
    assert len(changes) >= 2  # it did switch while the evolution ran
    assert world.poll() is None and all(a.poll() is None for a in agents)
