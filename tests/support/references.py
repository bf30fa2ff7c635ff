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
"""

from __future__ import annotations

import multiprocessing
import os
import traceback
from dataclasses import dataclass, field
from multiprocessing.connection import Connection
from typing import Any

Key = tuple[str, int, int, int]  # task, agents, population, seed
Asked = tuple[Key, int]  # and generations
ALIVE_CHECK_S = 1.0


@dataclass
class _Run:
    """One reference run, carried on as far as asked: its GA, fitness function and simulations per generation."""

    ga: Any
    fitness: Any
    simulations: list[int] = field(default_factory=list)

    def count(self, ga: Any, record: Any) -> None:
        self.simulations.append(self.fitness.simulations)


def _serve(requests: Connection, answers: Connection) -> None:
    """The helper's loop: answer each (key, generations) with (history rows, simulations so far), or an error."""
    from ebts_ga.child_processes import die_with_parent

    die_with_parent()
    if os.getppid() == 1:  # the test process died before the line above
        return
    os.nice(10)  # idle cores first: the tests' own processes keep their share of the machine
    from ebts_ga.core import SimpleGA, advance
    from ebts_ga.run.config import resolve_run_config
    from ebts_sim.evaluators import make_evaluator
    from ebts_sim.local_evolution import SkippingFitness

    runs: dict[Key, _Run] = {}
    while True:
        try:
            asked: Asked = requests.recv()
        except EOFError:
            return
        (task, agents, population, seed), generations = asked
        try:
            config = resolve_run_config(
                task=task, agents=agents, generations=generations, population=population, seed=seed
            )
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
            ga, simulations = run.ga, run.simulations
            rows = [(r.generation, r.best, r.mean, r.worst, r.std, r.evaluations) for r in ga.history[:generations]]
            answers.send((asked, rows, simulations[:generations], None))
        except Exception:  # noqa: BLE001 -- the test that asked shows it
            answers.send((asked, None, None, traceback.format_exc()))


class _Helper:
    """The helper process and what it has answered."""

    def __init__(self) -> None:
        context = multiprocessing.get_context('spawn')  # not fork: the test process may run DDS threads
        self.requests, child_requests = context.Pipe()
        child_answers, self.answers = context.Pipe()
        self.process = context.Process(
            target=_serve, args=(child_requests, child_answers), name='ebts-references', daemon=True
        )
        self.process.start()
        child_requests.close()
        child_answers.close()
        self.sent: set[Asked] = set()
        self.unmarked: list[Asked] = []  # asked for with no mark: computed only when the test got there
        self.answered: dict[Asked, tuple[list[tuple], list[int]]] = {}

    def ask(self, asked: Asked) -> None:
        if asked not in self.sent:
            self.sent.add(asked)
            self.requests.send(asked)

    def wait(self, asked: Asked) -> tuple[list[tuple], list[int]]:
        if asked not in self.sent:
            self.unmarked.append(asked)
        self.ask(asked)
        while asked not in self.answered:
            if not self.answers.poll(ALIVE_CHECK_S):
                if not self.process.is_alive():
                    raise RuntimeError(f'the reference helper died (exit code {self.process.exitcode})')
                continue
            done, rows, simulations, error = self.answers.recv()
            if error is not None:
                raise RuntimeError(f'reference run {done} failed in the helper:\n{error}')
            self.answered[done] = (rows, simulations)
        return self.answered[asked]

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
        _helper = _Helper()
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
