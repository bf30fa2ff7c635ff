"""The in-process runs that distributed runs are checked against, computed beside the tests.

A distributed run must give the history of the same run in one process (the
core's GA over the task's PyBullet evaluator, with exact skipping, as
``ebts_sim.local_evolution`` does it). Such a reference run takes seconds to
tens of seconds on a 2-core machine, so one helper process computes them
while the tests run:

* a test names the references it will ask for with
  ``@pytest.mark.reference(seed, generations, agents=2, population=10, task='collective')``;
* when the session starts, conftest hands the references of every selected
  test to the helper, in the order the tests will run;
* :func:`reference_history` and :func:`reference_simulations` wait for the
  one asked for (one no mark named is computed then, after those before it).

The helper keeps one run per task, agents, population and seed and carries
it on (``ebts_ga.core.advance``): a shorter history is a prefix of a longer
one, so the 6-generation history of a seed costs nothing once its 14 are
known, and its 14 cost 8 more once its 6 are. The helper runs at a lower
priority (nice 10), so it takes the cores the tests leave idle, and it dies
with the test process, whatever kills it.

Under pytest-xdist each test process has a helper, and every one of them is
handed the whole list (each process collects every test). They share the
work through one directory (``EBTS_REFERENCE_DIR``, made by the controlling
process): the first helper to reach a run's task, agents, population and
seed owns that run (an exclusive create of its owner file) and computes
each of its references in the list, the others pass on, and every answer is
a file there that any test process reads.
"""

from __future__ import annotations

import multiprocessing
import os
import pickle
import time
import traceback
from collections import deque
from dataclasses import dataclass, field
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Any

Key = tuple[str, int, int, int]  # task, agents, population, seed
Asked = tuple[Key, int]  # and generations
DIRECTORY_ENV = 'EBTS_REFERENCE_DIR'
POLL_S = 0.05
IDLE_NICE = 10  # a helper's priority while no test waits for it


@dataclass
class _Run:
    """One reference run, carried on as far as asked: its GA, fitness function and simulations per generation."""

    ga: Any
    fitness: Any
    simulations: list[int] = field(default_factory=list)

    def count(self, ga: Any, record: Any) -> None:
        self.simulations.append(self.fitness.simulations)


def _name(key: Key) -> str:
    return '-'.join(str(part) for part in key)


def _answer_path(directory: Path, asked: Asked) -> Path:
    return directory / f'{_name(asked[0])}-{asked[1]}.pickle'


def _owns(directory: Path, key: Key) -> bool:
    """Whether this process owns ``key``'s run: it owned it already, or it is the first to claim it."""
    path = directory / f'{_name(key)}.owner'
    try:
        fd = os.open(path, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
    except FileExistsError:
        return path.read_text() == str(os.getpid())  # empty only for a moment: another is writing its claim
    with os.fdopen(fd, 'w') as f:
        f.write(str(os.getpid()))
    return True


def _owner(directory: Path, key: Key) -> int | None:
    try:
        return int((directory / f'{_name(key)}.owner').read_text())
    except (OSError, ValueError):
        return None


def _raise_priority(pid: int) -> None:
    """Give helper ``pid`` the tests' priority while a test waits for it (it lowers its own after).

    The test's own process only waits meanwhile, so the helper takes the
    core it leaves; without the right to raise a priority (CAP_SYS_NICE), the
    helper stays where it is.
    """
    try:
        os.setpriority(os.PRIO_PROCESS, pid, 0)
    except (PermissionError, ProcessLookupError):
        pass


def _compute(runs: dict[Key, _Run], asked: Asked) -> tuple[list[tuple], list[int]]:
    """The history rows and simulations of ``asked``, carrying on this helper's run of its key."""
    from ebts_ga.core import SimpleGA, advance
    from ebts_ga.run.config import resolve_run_config
    from ebts_sim.evaluators import make_evaluator
    from ebts_sim.local_evolution import SkippingFitness

    (task, agents, population, seed), generations = asked
    config = resolve_run_config(task=task, agents=agents, generations=generations, population=population, seed=seed)
    # a new evaluator for each request: an evaluation does not depend on the evaluator's past
    evaluator = make_evaluator(config.task, config.agents, config.task_params)
    if asked[0] not in runs:
        runs[asked[0]] = _Run(SimpleGA(config.ga), SkippingFitness(evaluator))
    run = runs[asked[0]]
    run.fitness.evaluator = evaluator
    try:
        advance(run.ga, run.fitness, generations, run.count)
    finally:
        evaluator.close()
    rows = [(r.generation, r.best, r.mean, r.worst, r.std, r.evaluations) for r in run.ga.history[:generations]]
    return rows, run.simulations[:generations]


def _wanted(directory: Path) -> list[Asked]:
    """The references a test is waiting for now (their ``.wanted`` files), oldest first."""
    found = []
    for path in directory.glob('*.wanted'):
        try:
            found.append((path.stat().st_mtime, pickle.loads(path.read_bytes())))
        except (OSError, pickle.UnpicklingError, EOFError):
            continue  # being written: seen on the next look
    return [asked for _, asked in sorted(found)]


def _serve(directory: Path, requests: Connection) -> None:
    """The helper's loop: write the answer file of each (key, generations) asked whose key it owns.

    An answer is (history rows, simulations so far) or an error text. What a
    test waits for comes first; then the marks' list, in order. A request
    marked ``forced`` (a test asked for a reference no mark named) is computed
    whoever owns its key.
    """
    from ebts_ga.child_processes import die_with_parent

    die_with_parent()
    if os.getppid() == 1:  # the test process died before the line above
        return
    os.setpriority(os.PRIO_PROCESS, 0, IDLE_NICE)  # idle cores first: the tests' own processes keep their share
    runs: dict[Key, _Run] = {}
    queue: deque[tuple[Asked, bool]] = deque()
    while True:
        try:
            while requests.poll(0 if queue else POLL_S * 4):
                queue.append(requests.recv())
        except EOFError:
            return
        waited = [(a, False) for a in _wanted(directory)]
        forced = [item for item in queue if item[1]]
        for asked, force in forced + waited + list(queue):
            if _answer_path(directory, asked).exists() or not (force or _owns(directory, asked[0])):
                continue
            break
        else:
            queue.clear()  # all answered, or others' to compute
            continue
        if (asked, force) in queue:
            queue.remove((asked, force))
        path = _answer_path(directory, asked)
        try:
            answer: tuple = (*_compute(runs, asked), None)
        except Exception:  # noqa: BLE001 -- the test that asked shows it
            answer = (None, None, traceback.format_exc())
        part = path.with_suffix(f'.{os.getpid()}.part')
        part.write_bytes(pickle.dumps(answer))
        part.replace(path)  # whole or absent for the readers
        if not any(a[0] in runs and not _answer_path(directory, a).exists() for a in _wanted(directory)):
            os.setpriority(os.PRIO_PROCESS, 0, IDLE_NICE)  # a waiting test may have raised it: nobody waits now


class _Helper:
    """The helper process of this test process, and what it was asked."""

    def __init__(self, directory: Path) -> None:
        self.directory = directory
        context = multiprocessing.get_context('spawn')  # not fork: the test process may run DDS threads
        self.requests, child_requests = context.Pipe()
        self.process = context.Process(
            target=_serve, args=(directory, child_requests), name='ebts-references', daemon=True
        )
        self.process.start()
        child_requests.close()
        self.sent: set[Asked] = set()
        self.unmarked: list[Asked] = []  # asked for with no mark: computed only when the test got there
        self.answered: dict[Asked, tuple[list[tuple], list[int]]] = {}

    def ask(self, asked: Asked, forced: bool = False) -> None:
        if asked not in self.sent or forced:
            self.sent.add(asked)
            self.requests.send((asked, forced))

    def wait(self, asked: Asked) -> tuple[list[tuple], list[int]]:
        if asked not in self.answered:
            if asked not in self.sent:
                self.unmarked.append(asked)
                self.ask(asked, forced=True)
            self.answered[asked] = self._read(asked)
        return self.answered[asked]

    def _read(self, asked: Asked) -> tuple[list[tuple], list[int]]:
        path = _answer_path(self.directory, asked)
        if not path.exists():
            wanted = path.with_suffix(f'.{os.getpid()}.wanted')  # this one next, whichever helper owns it
            wanted.write_bytes(pickle.dumps(asked))
        raised = None
        while not path.exists():
            if not self.process.is_alive():
                raise RuntimeError(f'the reference helper died (exit code {self.process.exitcode})')
            owner = _owner(self.directory, asked[0])
            if owner is not None and owner != self.process.pid and not Path(f'/proc/{owner}').exists():
                raise RuntimeError(f'the reference helper {owner} that owns {asked[0]} died')
            if owner is not None and owner != raised:
                raised = owner
                _raise_priority(owner)
            time.sleep(POLL_S)
        rows, simulations, error = pickle.loads(path.read_bytes())
        if error is not None:
            raise RuntimeError(f'reference run {asked} failed in the helper:\n{error}')
        return rows, simulations

    def stop(self) -> None:
        self.requests.close()
        self.process.terminate()  # it may be computing a run nobody will ask for now
        self.process.join(10)


_helper: _Helper | None = None


def _asked(seed: int, generations: int, agents: int, population: int, task: str) -> Asked:
    return (task, agents, population, seed), generations


def _get() -> _Helper:
    global _helper
    if _helper is None:
        directory = os.environ.get(DIRECTORY_ENV)
        if not directory:
            raise RuntimeError(f'{DIRECTORY_ENV} is not set (conftest sets it for the session)')
        _helper = _Helper(Path(directory))
    return _helper


def prefetch(seed: int, generations: int, agents: int = 2, population: int = 10, task: str = 'collective') -> None:
    """Have the helper compute this reference run next after those asked before (conftest, from the marks)."""
    _get().ask(_asked(seed, generations, agents, population, task))


def reference_history(
    seed: int, generations: int, agents: int = 2, population: int = 10, task: str = 'collective'
) -> list[tuple]:
    """The run's history computed in one process (paper GA settings of the task), as ``history`` gives a run's."""
    return _get().wait(_asked(seed, generations, agents, population, task))[0]


def reference_simulations(seed: int, generations: int, agents: int = 2) -> list[int]:
    """Simulations so far after each generation of the same collective run in one process, with skipping."""
    return _get().wait(_asked(seed, generations, agents, 10, 'collective'))[1]


def unmarked() -> list[Asked]:
    """The reference runs asked for so far that no test's mark named (each cost the test its full time)."""
    return [] if _helper is None else list(_helper.unmarked)


def stop_helper() -> None:
    """End the helper process (the session is over)."""
    global _helper
    if _helper is not None:
        _helper.stop()
        _helper = None
