"""Running a campaign: one pool of local workers, coordinator processes started run by run over it.

Each run is an ordinary ``ebts_ga coordinator`` process with ``workers:=0``
(it starts no workers of its own) writing into the campaign's ``runs/``:
the workers, started once, hold every run's parameters and answer whichever
coordinator asks, so ``parallel`` runs at once share them, and one run's
generation barrier leaves the workers to the other. A run that was stopped
is continued with ``resume:=`` (bit-exact, as any resumed run); a finished
one is never started again. A local worker that exits is replaced (its
work goes to the others meanwhile, as in any run). Every process started
here dies with this one, however it ends.
"""

from __future__ import annotations

import os
import subprocess
import sys
import threading
import time
from dataclasses import dataclass

from tqdm import tqdm

from ..child_processes import installed_executable, start_child, stop_children
from ..cli import progress_bar
from ..run.directory_lock import DirectoryLock
from ..run.local_workers import LocalWorkers
from .plan import Campaign, PlannedRun

INTERRUPTED_STATUS = 130  # stopped by a signal; the same command continues the campaign
FAILED_STATUS = 4  # some run ended unfinished; the same command tries it again
JSON_TEXT_PARAMETERS = frozenset({'task_params'})  # string parameters that hold JSON
PROGRESS_LINE_S = 60.0  # without a terminal, one progress line this often
MAX_REPLACEMENTS = 5  # local workers started again after one exited, in one session


@dataclass
class RunningRun:
    """A coordinator process running (or resuming) one run of the campaign."""

    run: PlannedRun
    proc: subprocess.Popen[bytes]
    started: float
    resumed: bool


def coordinator_argv(campaign: Campaign, run: PlannedRun, executable: str) -> tuple[list[str], bool]:
    """The coordinator command line for a run, and whether it resumes one that was started before."""
    directory = campaign.run_dir(run)
    common = {'workers': '0', 'progress': 'false'}
    if (directory / 'run.json').exists():
        # session options (heartbeat_timeout, auth_key_file...) hold for every session; what fixes the run is in
        # its run.json, and the coordinator ignores such parameters when it resumes
        parameters = {**campaign.spec.parameters, 'resume': str(directory), **common}
        resumed = True
    else:
        parameters = {**run.coordinator_parameters(campaign.spec), 'output_dir': str(campaign.runs_dir), **common}
        resumed = False
    argv = [executable, '--ros-args']
    for key, value in parameters.items():
        if key in JSON_TEXT_PARAMETERS:  # rcl reads -p values as YAML: a JSON object must stay a string
            value = "'" + value.replace("'", "''") + "'"
        argv += ['-p', f'{key}:={value}']
    return argv, resumed


class CampaignRunner:
    """Runs every unfinished run of a campaign, ``parallel`` at a time, over ``workers`` local workers."""

    def __init__(self, campaign: Campaign, workers: int, parallel: int, stop: threading.Event, progress: bool = True):
        self.campaign = campaign
        self.workers = workers
        self.parallel = parallel
        self.stop = stop
        self.show_progress = progress
        self.failed: list[str] = []

    def say(self, text: str) -> None:
        """One line of news on stderr (above the progress bar)."""
        tqdm.write(f'[experiment] {text}', file=sys.stderr)

    def run(self) -> int:
        """Run the campaign until it is finished or stopped; returns the exit status.

        DirectoryInUseError, before anything is written, while another runner holds the campaign.
        """
        c = self.campaign
        lock = DirectoryLock.acquire(c.directory, 'campaign runner')  # released when this returns or the process dies
        try:
            return self._run_locked()
        finally:
            lock.release()

    def _run_locked(self) -> int:
        c = self.campaign
        executable = installed_executable('ebts_ga', 'coordinator')
        progress = c.progress()
        totals = {name: p.total for name, p in progress.items()}
        todo = [r for r in c.spec.runs() if not progress[r.name].finished]
        finished = len(c.spec.runs()) - len(todo)
        c.log('session', runs=len(c.spec.runs()), finished=finished, workers=self.workers, parallel=self.parallel)
        logged = {e.get('run') for e in c.events() if e.get('event') == 'run_finished'}
        for run in c.spec.runs():  # finished just before a kill, before this was told: the log stays complete
            if progress[run.name].finished and run.name not in logged:
                c.log('run_finished', run=run.name, generations=progress[run.name].total, found=True)
        self.say(f'{c.directory}: {finished} of {len(c.spec.runs())} runs finished, {len(todo)} to go')
        if not todo:
            return 0
        c.logs_dir.mkdir(parents=True, exist_ok=True)
        key = c.spec.parameters.get('auth_key_file', '')  # the runs' key signs the workers' answers too
        pools = [LocalWorkers(self.workers, 'campaign', c.logs_dir / 'workers', auth_key_file=key)]
        bar = progress_bar(
            sum(totals.values()),
            'campaign',
            'gen',
            shown=self.show_progress,
            initial=sum(min(p.done, totals[n]) for n, p in progress.items()),
            terminal_only=True,
        )
        running: list[RunningRun] = []
        plain = self.show_progress and bar.disable  # no terminal: a line of progress now and then instead
        next_line = time.monotonic() + PROGRESS_LINE_S
        try:
            while (todo or running) and not self.stop.is_set():
                while todo and len(running) < self.parallel:
                    running.append(self._start(todo.pop(0), executable))
                for r in [r for r in running if r.proc.poll() is not None]:
                    running.remove(r)
                    self._ended(r)
                for worker_id, code in [e for pool in pools for e in pool.exited()]:
                    c.log('worker_exited', worker=worker_id, status=code)
                    if len(pools) <= MAX_REPLACEMENTS:  # the pool stays full; a worker that always dies is let go
                        log_dir = c.logs_dir / 'workers' / f'replacement{len(pools)}'
                        pools.append(LocalWorkers(1, 'campaign', log_dir, auth_key_file=key))
                        self.say(f'worker {worker_id} exited with status {code}; started another')
                    else:
                        self.say(f'worker {worker_id} exited with status {code}; {MAX_REPLACEMENTS} replaced already')
                done = sum(min(p.done, totals[n]) for n, p in c.progress().items())  # a few small files
                bar.update(done - bar.n)
                bar.set_postfix_str(', '.join(r.run.name for r in running), refresh=False)
                if plain and time.monotonic() >= next_line:
                    next_line += PROGRESS_LINE_S
                    self.say(
                        f'{done} of {bar.total} generations ({100 * done / max(bar.total, 1):.1f} %); '
                        f'running {", ".join(r.run.name for r in running) or "nothing"}'
                    )
                self.stop.wait(0.5)
        finally:
            stop_children([r.proc for r in running])  # SIGINT: each saves its last complete generation
            for pool in pools:
                pool.stop()
            bar.close()
        if running or todo:
            c.log('stopped', unfinished=[r.run.name for r in running] + [r.name for r in todo])
            self.say('stopped; run the same command again to continue where the runs stopped')
            return INTERRUPTED_STATUS
        c.log('campaign_done', failed=self.failed)
        if self.failed:
            self.say(f'{len(self.failed)} runs did not finish ({", ".join(self.failed)}); see logs/, then run again')
            return FAILED_STATUS
        self.say('every run finished')
        return 0

    def _start(self, run: PlannedRun, executable: str) -> RunningRun:
        argv, resumed = coordinator_argv(self.campaign, run, executable)
        log = self.campaign.logs_dir / f'{run.name}.log'
        proc = start_child(argv, log, env=dict(os.environ))
        self.campaign.log('run_started', run=run.name, resumed=resumed, pid=proc.pid)
        self.say(f'{run.name}: {"resumed" if resumed else "started"}')
        return RunningRun(run, proc, time.monotonic(), resumed)

    def _ended(self, r: RunningRun) -> None:
        c, name = self.campaign, r.run.name
        progress = c.progress()[name]
        wall = round(time.monotonic() - r.started, 3)
        if progress.finished:
            c.log('run_finished', run=name, wall_s=wall, generations=progress.total, resumed=r.resumed)
            self.say(f'{name}: finished ({progress.total} generations, {wall:.1f} s this session)')
            return
        last = _last_line(c.logs_dir / f'{name}.log')
        c.log('run_failed', run=name, status=r.proc.returncode, generations=progress.done, reason=last)
        self.say(f'{name}: ended with status {r.proc.returncode} after {progress.done} generations: {last}')
        self.failed.append(name)


def _last_line(path: os.PathLike[str] | str) -> str:
    try:
        with open(path, 'rb') as f:
            lines = [line.strip() for line in f.read().decode(errors='replace').splitlines() if line.strip()]
    except OSError:
        return ''
    return lines[-1] if lines else ''
