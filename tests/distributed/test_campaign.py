"""``ros2 run ebts_ga experiment``: a campaign of conditions x seeds over one pool of workers, killed and continued."""

from __future__ import annotations

import json
import os
import signal
from pathlib import Path

import pytest

from conftest import run_cmd
from support.errors import one_error_line
from support.processes import children_of, gone, wait_for
from support.ros_probe import Probe
from support.runs import checkpoint_generation, history, read_bag, reference_history, run_budget, start_worker

CONDITIONS = (('collective', 2), ('hand', 2))
SEEDS = (1, 2)
GENERATIONS = 5
POPULATION = 6
PLAN = [
    '--conditions',
    *(f'{t}:{a}' for t, a in CONDITIONS),
    '--seeds',
    '1-2',
    '--generations',
    str(GENERATIONS),
    '--set',
    f'population={POPULATION}',
    '--set',
    'heartbeat_timeout=1.5',
]
BUDGET = len(CONDITIONS) * len(SEEDS) * run_budget(GENERATIONS, population=POPULATION)


def plan_references(test):
    """Marks the test with the in-process runs of the plan's conditions and seeds (support.references)."""
    for task, agents in CONDITIONS:
        for seed in SEEDS:
            test = pytest.mark.reference(seed, GENERATIONS, agents=agents, population=POPULATION, task=task)(test)
    return test


def experiment(directory, *args) -> list[str]:
    return ['ros2', 'run', 'ebts_ga', 'experiment', str(directory), *map(str, args), '--no-progress']


def descendants(pid: int) -> list[int]:
    out, todo = [], [pid]
    while todo:
        kids = children_of(todo.pop())
        out += kids
        todo += kids
    return out


@plan_references
def test_a_killed_campaign_continues_where_it_stopped_and_every_run_is_as_if_uninterrupted(procs, tmp_path):
    campaign = tmp_path / 'campaign'
    runs = campaign / 'runs'
    first = procs.start(experiment(campaign, *PLAN, '--workers', 1, '--parallel', 2), 'experiment1')

    def one_finished_one_part_way():
        generations = [checkpoint_generation(d) for d in runs.glob('*')] if runs.exists() else []
        return GENERATIONS - 1 in generations and any(0 <= g < GENERATIONS - 1 for g in generations)

    wait_for(one_finished_one_part_way, BUDGET, interval=0.02, what='one run finished and one part-way')
    started = descendants(first.pid)  # two coordinators and the worker
    assert len(started) == 3, started
    os.kill(first.pid, signal.SIGKILL)
    first.wait(10)
    wait_for(lambda: gone(started), 10, what='its coordinators and worker to die with it')
    # finished: the last generation checkpointed and the outputs written (a kill can come between the two)
    done = {d.name: d for d in runs.glob('*') if checkpoint_generation(d) == GENERATIONS - 1}
    finished = {name: d for name, d in done.items() if (d / 'history.csv').exists()}
    stamps = {name: os.stat(d / 'checkpoint.json').st_mtime_ns for name, d in finished.items()}
    cut = {d.name for d in runs.glob('*') if (d / 'run.json').exists() and d.name not in finished}

    second = procs.start(experiment(campaign, '--workers', 2), 'experiment2')  # the plan comes from the directory
    wait_for(lambda: second.poll() is not None, BUDGET, what='the continued campaign')
    out = procs.output(second)
    assert second.returncode == 0, out[-3000:]
    assert f'{len(finished)} of 4 runs finished' in out
    names = sorted(d.name for d in runs.iterdir())
    assert names == sorted(f'{t}-{a}a-s{s}' for t, a in CONDITIONS for s in SEEDS)
    for task, agents in CONDITIONS:
        for seed in SEEDS:
            run_dir = runs / f'{task}-{agents}a-s{seed}'
            expected = reference_history(seed, GENERATIONS, agents=agents, population=POPULATION, task=task)
            assert history(run_dir) == expected, run_dir.name
    for name, d in finished.items():  # not run again
        assert os.stat(d / 'checkpoint.json').st_mtime_ns == stamps[name]
        assert len(list(d.glob('*.mcap'))) == 1
    for name in cut:  # resumed: a second session's bag file
        assert len(list((runs / name).glob('*.mcap'))) == 2, name
    events = [json.loads(line) for line in (campaign / 'campaign_log.jsonl').read_text().splitlines()]
    sessions = [e for e in events if e['event'] == 'session']
    assert [s['finished'] for s in sessions] == [0, len(finished)]
    resumed = {e['run'] for e in events if e['event'] == 'run_started' and e['resumed']}
    assert resumed == cut
    assert {e['run'] for e in events if e['event'] == 'run_finished'} == set(names)

    again = run_cmd(experiment(campaign), env=procs.env, timeout=60)  # finished: nothing to do
    assert again.returncode == 0 and '4 of 4 runs finished, 0 to go' in again.stderr, again.stderr


def test_a_second_campaign_runner_on_a_live_campaign_is_refused_before_it_touches_it(procs, tmp_path):
    campaign = tmp_path / 'campaign'
    plan = ['--conditions', 'collective:2', '--seeds', '1', '--generations', 200, '--set', 'population=4']
    first = procs.start(experiment(campaign, *plan, '--workers', 1), 'experiment1')
    run_dir = campaign / 'runs' / 'collective-2a-s1'
    wait_for(lambda: checkpoint_generation(run_dir) >= 0, BUDGET, what='the first runner to start its run')
    log = (campaign / 'campaign_log.jsonl').read_text()
    second = run_cmd(experiment(campaign, '--workers', 1), env=procs.env, timeout=60)
    assert first.poll() is None, 'the first runner ended before the second tried'
    assert second.returncode == 2, second.stderr
    line = one_error_line('experiment', second)
    assert f'{campaign} is in use by campaign runner pid {first.pid} on ' in line, line
    assert (campaign / 'campaign_log.jsonl').read_text().startswith(log)  # it logged no session of its own
    first.send_signal(signal.SIGINT)
    assert first.wait(60) == 130
    sessions = [json.loads(x) for x in (campaign / 'campaign_log.jsonl').read_text().splitlines()]
    assert [e['event'] for e in sessions].count('session') == 1


def test_a_run_that_cannot_be_continued_is_reported_and_the_others_go_on(procs, tmp_path):
    campaign = tmp_path / 'campaign'
    plan = ['--conditions', 'collective:2', '--seeds', '1-2', '--generations', 3, '--set', 'population=4']
    first = procs.start(experiment(campaign, *plan, '--workers', 1), 'experiment1')
    seed_1 = campaign / 'runs' / 'collective-2a-s1'
    wait_for(lambda: checkpoint_generation(seed_1) >= 0, BUDGET, interval=0.02, what="seed 1's first generation")
    os.kill(first.pid, signal.SIGKILL)
    first.wait(10)
    (seed_1 / 'checkpoint.json').write_text('{"ga": ')  # damaged while the campaign was down

    second = procs.start(experiment(campaign, '--workers', 1), 'experiment2')
    wait_for(lambda: second.poll() is not None, BUDGET, what='the continued campaign')
    out = procs.output(second)
    assert second.returncode == 4, out[-3000:]
    assert 'Traceback' not in out
    assert 'collective-2a-s1: ended with status' in out and 'checkpoint.json is damaged' in out
    assert checkpoint_generation(campaign / 'runs' / 'collective-2a-s2') == 2  # the other run went on
    assert (seed_1 / 'checkpoint.json').read_text() == '{"ga": '  # nothing overwritten
    events = [json.loads(line) for line in (campaign / 'campaign_log.jsonl').read_text().splitlines()]
    (failure,) = [e for e in events if e['event'] == 'run_failed']
    assert failure['run'] == 'collective-2a-s1' and 'checkpoint.json is damaged' in failure['reason']


@pytest.mark.reference(1, 4, population=4)
@pytest.mark.reference(2, 4, population=4)
def test_a_worker_that_dies_is_replaced_and_the_campaign_ends_as_if_it_had_not(procs, tmp_path):
    campaign = tmp_path / 'campaign'
    plan = ['--conditions', 'collective:2', '--seeds', '1-2', '--generations', 4, '--set', 'population=4']
    proc = procs.start(experiment(campaign, *plan, '--set', 'heartbeat_timeout=1.5', '--workers', 1), 'experiment')
    seed_1 = campaign / 'runs' / 'collective-2a-s1'
    wait_for(lambda: checkpoint_generation(seed_1) >= 1, BUDGET, interval=0.02, what="seed 1's generation 1")
    (worker,) = [p for p in children_of(proc.pid) if 'ebts_sim/worker' in Path(f'/proc/{p}/cmdline').read_text()]
    os.kill(worker, signal.SIGKILL)
    wait_for(lambda: proc.poll() is not None, BUDGET, what='the campaign')
    out = procs.output(proc)
    assert proc.returncode == 0, out[-3000:]
    assert 'exited with status -9; started another' in out
    for seed in SEEDS:
        expected = reference_history(seed, 4, population=4)
        assert history(campaign / 'runs' / f'collective-2a-s{seed}') == expected
    events = [json.loads(line) for line in (campaign / 'campaign_log.jsonl').read_text().splitlines()]
    assert [e['status'] for e in events if e['event'] == 'worker_exited'] == [-9]


@pytest.mark.parametrize(
    ('args', 'message'),
    [
        (['--conditions', 'collective:9', '--seeds', '1'], "condition 'collective:9': agents must be"),
        (['--conditions', 'walking:2', '--seeds', '1'], "condition 'walking:2': task must be one of"),
        (['--conditions', 'collective', '--seeds', '1'], "condition 'collective' is not task:agents"),
        (['--conditions', 'hand:2', '--seeds', '3-1'], "seeds '3-1': '3-1' is not a seed or a range"),
        (['--conditions', 'hand:2', '--seeds', '1', '--set', 'seed=4'], 'seed: set by the campaign itself'),
        (['--conditions', 'hand:2', '--seeds', '1', '--set', 'population'], "--set 'population' is not key=value"),
        (['--conditions', 'hand:2'], 'a new campaign needs both --conditions and --seeds'),
        ([], 'is not a campaign (no campaign.json)'),
        (['--conditions', 'hand:2', 'hand:2', '--seeds', '1'], 'a condition is given twice'),
        (['--conditions', 'collective:2@diag', '--seeds', '1'], "variant 'diag' is not defined"),
        (['--conditions', 'hand:2', '--seeds', '1', '--variant', 'x={}'], "variant 'x' is defined but no condition"),
        (
            ['--conditions', 'collective:4@d', '--seeds', '1', '--variant', 'd={"start_spots": [1, 4]}'],
            'condition collective:4@d: start_spots names 2 spots for 4 robots',
        ),
        (['--conditions', 'hand:2@d', '--seeds', '1', '--variant', 'd=[1]'], 'variant d must be a JSON object'),
        (
            ['--conditions', 'hand:2@d', '--seeds', '1', '--variant', 'd={"warp": 1}'],
            'unknown HandParams parameters: warp',
        ),
    ],
)
def test_a_bad_plan_gives_one_line_and_starts_nothing(tmp_path, args, message):
    directory = tmp_path / 'campaign'
    result = run_cmd(experiment(directory, *args), timeout=30)
    assert result.returncode == 2
    assert message in one_error_line('experiment', result)
    assert not (directory / 'campaign.json').exists()


def test_another_plan_on_an_existing_campaign_is_refused(tmp_path):
    directory = tmp_path / 'campaign'
    (directory / 'runs').mkdir(parents=True)
    plan = {'campaign_version': 1, 'conditions': ['hand:2'], 'seeds': [1], 'generations': 3, 'parameters': {}}
    (directory / 'campaign.json').write_text(json.dumps(plan))
    result = run_cmd(experiment(directory, '--conditions', 'hand:4', '--seeds', '1', '--generations', 3), timeout=30)
    assert result.returncode == 2
    assert 'is a campaign of another plan' in one_error_line('experiment', result)
    assert json.loads((directory / 'campaign.json').read_text()) == plan


@pytest.mark.reference(1, 60, population=4)
def test_a_signed_campaign_stays_signed_when_continued_and_a_keyless_worker_gets_none_of_its_work(procs, tmp_path):
    key = tmp_path / 'run.key'
    made = run_cmd(['ros2', 'run', 'ebts_ga', 'keygen', str(key)], env=procs.env)
    assert made.returncode == 0, made.stderr
    stranger = start_worker(procs, 'stranger')  # no key: its heartbeats are unsigned
    # the stranger must heartbeat before the campaign starts, or a fast run can end before it is ever heard
    probe = Probe(int(procs.env['ROS_DOMAIN_ID']))
    try:
        wait_for(
            lambda: any(w.worker_id == 'stranger' for w in probe.messages('workers')),
            60,
            what='the stranger to heartbeat',
        )
    finally:
        probe.close()
    campaign = tmp_path / 'campaign'
    # 60 generations: 4 ended before the coordinator heard the stranger once worlds were made per batch, and
    # 20 did once, in a full suite on a fast AMD EPYC (a run of 2-3 s; the stranger's discovery took longer)
    plan = ['--conditions', 'collective:2', '--seeds', '1', '--generations', 60, '--set', 'population=4']
    first = procs.start(experiment(campaign, *plan, '--set', f'auth_key_file={key}', '--workers', 1), 'experiment1')
    run_dir = campaign / 'runs' / 'collective-2a-s1'
    log_file = campaign / 'logs' / 'collective-2a-s1.log'
    refused = 'worker stranger: its heartbeats are unsigned; it gets no work'

    def refused_and_part_way() -> bool:  # the first session knew the stranger while it gave out work
        return checkpoint_generation(run_dir) >= 1 and log_file.exists() and refused in log_file.read_text()

    wait_for(
        lambda: first.poll() is not None or refused_and_part_way(),
        BUDGET,
        interval=0.02,
        what='the stranger refused and generation 1',
    )
    assert first.poll() is None, (
        'the first session ended before it refused the stranger: ' + log_file.read_text()[-2000:]
    )
    os.kill(first.pid, signal.SIGKILL)
    first.wait(10)
    assert checkpoint_generation(run_dir) < 59  # cut: the second session has generations to run

    second = procs.start(experiment(campaign, '--workers', 1), 'experiment2')  # the key comes from the plan
    wait_for(lambda: second.poll() is not None, BUDGET, what='the continued campaign')
    assert second.returncode == 0, procs.output(second)[-3000:]
    assert history(run_dir) == reference_history(1, 60, population=4)
    log = log_file.read_text()
    assert log.count('traffic signed with key') == 2 and 'traffic unsigned' not in log  # both sessions
    workers = {i.worker_id for i in read_bag(run_dir)['/ebts/individuals']}
    assert workers and 'stranger' not in workers
    assert stranger.poll() is None
