"""Every command of README.md's bash blocks runs as typed, through ``bash -c``, top to bottom.

Each line of a ```bash block that starts with ``ros2 run``, ``ros2 bag`` or
``bash scripts/`` is run exactly as written, in a fresh directory, in the
test's own ROS domain, in README order (later commands read what earlier
ones wrote, as a reader's would). A line may only get limits appended
(LIMITS, ONE_LOCAL_WORKER), e.g. ``-p generations:=2``. Nodes that run until stopped (workers,
agents, the live world) are started in the background, must show that they
came up, and must exit 0 on Ctrl-C at the end of their block; a coordinator
that waits for such workers must end 0 once they are there.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import time
from pathlib import Path

import pytest

from conftest import REPO, run_cmd
from support.processes import wait_for

README = REPO / 'README.md'
# what may be appended to a line, by the first pattern it matches: limits only, so that the suite stays short
LIMITS = (
    (r'^bash scripts/evolve\.sh', ' -p generations:=2 -p output_dir:={tmp}/runs'),  # its runs stay out of the checkout
    (r'^bash scripts/test\.sh$', ' --quick --collect-only -q -n 0'),  # this very suite: only collected, in one process
    (r'^ros2 run ebts_ga coordinator .*(run_id:=demo|resume:=)', ''),  # the demo's 20 generations are read later
    (r'^ros2 run ebts_ga coordinator ', ' -p generations:=2'),
    (r'^ros2 run ebts_sim evolve ', ' --generations 2'),
    (r'^ros2 run ebts_ga experiment \S+ --conditions', ' --seeds 1 --generations 2'),
)
# A run that starts its own workers starts one, not one per core: 2-generation runs need no more, and each
# worker process costs about 2.5 CPU s (imports, numba's kernels, the physics fingerprint) on a 2-core
# machine the rest of the suite shares. Lines that choose their workers (workers:=0 waits for the block's) keep them.
ONE_LOCAL_WORKER = (
    (r'^(bash scripts/evolve\.sh|ros2 run ebts_ga coordinator )(?!.*\bworkers:=)', ' -p workers:=1'),
    (r'^ros2 run ebts_ga experiment \S+ --conditions(?!.*--workers)', ' --workers 1'),
)
# nodes that run until stopped, and the log line that says they are up
SERVICES = (
    (r'^ros2 run ebts_sim worker\b', 'ready: tasks'),
    (r'^ros2 run ebts_ga agent\b', 'running a '),
    (r'^ros2 run ebts_sim world\b', 'episode '),
)
WAITS_FOR_WORKERS = r'^ros2 run ebts_ga coordinator .*workers:=0\b'
RUN_TIMEOUT_S = 240.0


def readme_blocks() -> list[list[str]]:
    """The command lines of each ```bash block of README.md, in order."""
    blocks: list[list[str]] = []
    current: list[str] | None = None
    for line in README.read_text().splitlines():
        if current is None:
            if line.strip() == '```bash':
                current = []
        elif line.strip() == '```':
            blocks.append(current)
            current = None
        elif re.match(r'(ros2 run |ros2 bag |bash scripts/)', line.strip()):
            current.append(line.strip())
    return [b for b in blocks if b]


def limited(line: str, tmp: Path) -> str:
    """The line with the first matching limit of LIMITS, then that of ONE_LOCAL_WORKER, appended."""
    for rules in (LIMITS, ONE_LOCAL_WORKER):
        limit = next((limit for pattern, limit in rules if re.search(pattern, line)), '')
        line += limit.format(tmp=tmp)
    return line


def service_sign(line: str) -> str | None:
    return next((sign for pattern, sign in SERVICES if re.search(pattern, line)), None)


@pytest.mark.timeout(1200)
def test_every_command_in_readme_runs_as_typed(ros_env, procs, tmp_path):
    blocks = readme_blocks()
    lines = [line for block in blocks for line in block]
    assert len(lines) >= 20 and any(line.startswith('bash scripts/evolve.sh') for line in lines), lines
    work = tmp_path / 'reader'
    work.mkdir()
    failures: list[str] = []
    number = 0  # of the line in README order: names the log of a node started in the background
    for block in blocks:
        background: list[tuple[str, subprocess.Popen, str | None]] = []
        for line in block:
            command = limited(line, tmp_path)
            cwd = REPO if line.startswith('bash scripts/') else work
            sign = service_sign(line)
            if sign is not None or re.search(WAITS_FOR_WORKERS, line):
                proc = procs.start(['bash', '-c', command], f'line{number}', cwd=cwd)
                background.append((command, proc, sign))
            else:
                started, cpu = time.monotonic(), children_cpu()
                done = run_cmd(['bash', '-c', command], env=ros_env, cwd=cwd, timeout=RUN_TIMEOUT_S)
                with open(tmp_path / 'timings.txt', 'a') as log:  # where the test's time goes
                    log.write(f'{time.monotonic() - started:6.1f} s {children_cpu() - cpu:6.1f} CPU s  {command}\n')
                output = done.stdout + done.stderr
                if done.returncode != 0 or 'Traceback' in output:
                    failures.append(f'{command}\n  exit {done.returncode}: {output[-1500:]}')
            number += 1
        failures += settle(procs, background)
    assert not failures, '\n'.join(failures)


def settle(procs, background) -> list[str]:
    """End a block: coordinators waiting for its workers must finish 0; each node must come up and stop on SIGINT."""
    failures = []
    for command, proc, sign in background:
        if sign is None:  # a coordinator waiting for this block's workers
            try:
                proc.wait(RUN_TIMEOUT_S)
            except subprocess.TimeoutExpired:
                proc.kill()
            if proc.returncode != 0:
                failures.append(f'{command}\n  exit {proc.returncode}: {procs.output(proc)[-1500:]}')
    for command, proc, sign in background:
        if sign is None:
            continue
        try:
            wait_for(lambda p=proc, s=sign: sign_or_exit(procs, p, s), 90, what=f'{sign!r} from {command}')
        except TimeoutError as exc:
            failures.append(f'{command}\n  {exc}: {procs.output(proc)[-1500:]}')
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)  # Ctrl-C, as a user stops it
        try:
            proc.wait(30)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
        output = procs.output(proc)
        if proc.returncode != 0 or 'Traceback' in output:
            failures.append(f'{command}\n  exit {proc.returncode} after Ctrl-C: {output[-1500:]}')
    return failures


def children_cpu() -> float:
    """CPU seconds of this process's waited-for children so far (a line's, with what it started and waited for)."""
    times = os.times()
    return times.children_user + times.children_system


def sign_or_exit(procs, proc, sign: str) -> bool:
    return sign in procs.output(proc) or proc.poll() is not None
