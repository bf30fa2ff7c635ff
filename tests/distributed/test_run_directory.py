"""Nothing from outside damages a run's directory: one coordinator owns it, and a full disk ends the run in one line."""

from __future__ import annotations

import json
import shutil
import subprocess

import pytest

from conftest import run_cmd
from support.errors import one_error_line
from support.processes import wait_for
from support.runs import (
    checkpoint_generation,
    history,
    reference_history,
    run_budget,
    start_coordinator,
    start_worker,
    wait_done,
)


def bag_check(env, run_dir) -> subprocess.CompletedProcess:
    return run_cmd(['ros2', 'run', 'ebts_ga', 'bag', 'check', str(run_dir)], env=env)


@pytest.mark.reference(4, 6)
def test_a_second_coordinator_on_a_live_run_is_refused_before_it_touches_it(procs, tmp_path):
    start_worker(procs, 'w')
    first, run_dir = start_coordinator(
        procs, 'first', generations=6, workers=0, seed=4, output_dir=tmp_path, run_id='owned'
    )
    wait_for(lambda: checkpoint_generation(run_dir) >= 0, run_budget(1), what='generation 0')
    before = sorted(p.name for p in run_dir.iterdir())
    second = run_cmd(
        ['ros2', 'run', 'ebts_ga', 'coordinator', '--ros-args', '-p', f'resume:={run_dir}', '-p', 'workers:=0'],
        env=procs.env,
    )
    assert first.poll() is None, 'the run ended before the second coordinator tried it'
    assert second.returncode == 2, second.stderr
    line = one_error_line('coordinator', second)
    assert f'run owned: {run_dir} is in use by coordinator pid ' in line, line
    holder = json.loads((run_dir / '.ebts.lock').read_text())
    assert f'pid {holder["pid"]} on {holder["host"]}' in line
    assert sorted(p.name for p in run_dir.iterdir()) == before  # no file made, none moved
    wait_done(procs, first, timeout=run_budget(6))
    assert history(run_dir) == reference_history(4, 6)
    check = bag_check(procs.env, run_dir)
    assert check.returncode == 0 and '0 problems;' in check.stdout, check.stdout  # the live run's record is whole


GENERATIONS = 12
SMALL_DISK = '56k'  # run.json, the metadata and a few generations' chunks fit; 12 generations do not


@pytest.mark.reference(5, GENERATIONS)
def test_a_full_disk_ends_the_run_with_one_line_and_a_resume_on_a_disk_with_space_equals_the_uninterrupted_run(
    procs, tmp_path
):
    small = tmp_path / 'small'
    small.mkdir()
    subprocess.run(['mount', '-t', 'tmpfs', '-o', f'size={SMALL_DISK}', 'tmpfs', str(small)], check=True)
    try:
        start_worker(procs, 'w')
        coordinator, run_dir = start_coordinator(
            procs, 'full', generations=GENERATIONS, workers=0, seed=5, output_dir=small, run_id='full'
        )
        wait_for(lambda: coordinator.poll() is not None, run_budget(GENERATIONS), what='the coordinator to stop')
        out = procs.output(coordinator)
        moved = tmp_path / 'moved' / 'full'
        shutil.copytree(run_dir, moved)
    finally:
        subprocess.run(['umount', '-l', str(small)], check=True)
    assert coordinator.returncode == 5, out[-3000:]
    assert 'Traceback' not in out, out[-3000:]
    line = out.strip().splitlines()[-1]
    assert line.startswith(f'coordinator: error: cannot write {run_dir}/'), line
    resume = f'ros2 run ebts_ga coordinator --ros-args -p resume:={run_dir}'
    assert line.endswith(f': No space left on device; the run is resumable: {resume}'), line
    cut = checkpoint_generation(moved)
    assert 0 <= cut < GENERATIONS - 1, cut  # it stopped part-way, with complete generations kept
    assert history_lines(moved) >= cut + 1
    assert bag_check(procs.env, moved).returncode in (0, 3)  # readable up to the cut (3: cut, nothing damaged)
    resumed, _ = start_coordinator(procs, 'resumed', resume=moved, workers=0)
    wait_done(procs, resumed, timeout=run_budget(GENERATIONS))
    assert history(moved) == reference_history(5, GENERATIONS)


def history_lines(run_dir) -> int:
    return len((run_dir / 'history.jsonl').read_text().splitlines())
