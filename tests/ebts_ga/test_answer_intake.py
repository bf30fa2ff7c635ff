"""The answer intake without ROS: signature, field checks, accept, retry, malformed, late, duplicate, verification."""

from __future__ import annotations

from typing import Any

import pytest

from ebts_ga.run.answer_intake import AnswerIntake
from ebts_ga.run.answers import AnswerShape
from ebts_ga.run.config import resolve_run_config
from ebts_ga.run.evolution import CompletedGeneration, Evolution
from ebts_ga.run.scheduler import Assignment, Scheduler
from ebts_ga.run.store import RunStore
from ebts_msgs.msg import EpisodeResult, EvaluationResult, Fitness, WorkerEvent

POPULATION = 4


class Told:
    """What the intake told: (worker, kind, detail) events and forged messages."""

    def __init__(self) -> None:
        self.events: list[tuple[str, int, str]] = []
        self.forgeries: list[tuple[str, str]] = []

    def worker_event(self, worker_id: str, kind: int, detail: str = '') -> None:
        self.events.append((worker_id, kind, detail))

    def forged(self, worker_id: str, detail: str) -> None:
        self.forgeries.append((worker_id, detail))

    def kinds(self) -> list[int]:
        return [kind for _, kind, _ in self.events]


class Run:
    """A run of 3 generations of 4 genomes, one worker 'w1' holding it, the first generation assigned."""

    def __init__(
        self, tmp_path, *, refusal=lambda _: '', max_attempts: int = 2, verify_fraction: float = 0.0, run_id='intake'
    ):
        self.config = resolve_run_config(
            task='collective', agents=2, generations=3, population=POPULATION, seed=4, run_id=run_id
        )
        self.store = RunStore.create(tmp_path, self.config)
        self.evolution = Evolution(self.store)
        self.shape = AnswerShape.of(self.config)
        self.scheduler = Scheduler(max_batch=POPULATION * self.shape.episodes, row=self.shape.episodes)
        self.told = Told()
        self.completed: list[CompletedGeneration] = []
        self.intake = AnswerIntake(
            self.config.run_id,
            self.shape,
            self.scheduler,
            self.evolution,
            self.told,
            self.completed.append,
            refusal=refusal,
            max_attempts=max_attempts,
            verify_fraction=verify_fraction,
            resume_hint=', resume',
        )
        self.scheduler.heartbeat('w1', True, 0.0)
        self.scheduler.heartbeat('w2', True, 0.0)
        plan = self.evolution.start_batch()
        assert plan is not None
        assert self.intake.start_generation(self.evolution.next_generation, plan) is None

    def assign(self) -> list[Assignment]:
        return self.scheduler.assign(0.0)

    def answer(self, a: Assignment, *, e1: float = 1.5, status: int = Fitness.STATUS_OK, **fields: Any):
        """The honest answer to an assignment (every episode's outcome ``e1``), with ``fields`` changed."""
        results = []
        for index, episodes in self.intake.episodes_by_genome(a.indices):
            f = Fitness(generation=a.generation, index=index, status=status, error='broken' if status else '')
            usage = [0] * self.shape.rows
            usage[index] = self.shape.episode_usage
            if status == Fitness.STATUS_OK:
                f.episodes = [EpisodeResult(episode=e, e1=e1 + index, e2=0.0, row_usage=usage) for e in episodes]
                f.fitness = sum(e.e1 + e.e2 for e in f.episodes)
                f.row_usage = [u * len(episodes) for u in usage]
            results.append(f)
        msg = EvaluationResult(
            run_id=self.config.run_id, worker_id=a.worker_id, request_id=a.request_id, results=results
        )
        for key, value in fields.items():
            setattr(msg, key, value)
        return msg


def test_answers_count_and_complete_the_generation_with_each_genome_fitness(tmp_path):
    run = Run(tmp_path)
    assignments = run.assign()
    assert {a.worker_id for a in assignments} == {'w1', 'w2'}
    for a in assignments:
        run.intake.take(run.answer(a))
    assert len(run.completed) == 1 and run.told.events == []
    done = run.completed[0]
    assert sorted(done.answers) == list(range(POPULATION))
    # each genome's fitness is the sum of its 8 episodes' E1 + E2, whoever simulated them
    assert [done.answers[i].episodes[0].e1 for i in range(POPULATION)] == [1.5 + i for i in range(POPULATION)]
    assert done.record.best == 8 * (1.5 + POPULATION - 1)


def test_a_refused_signature_is_forged_and_counts_for_nothing(tmp_path):
    run = Run(tmp_path, refusal=lambda msg: 'not signed with the run key' if msg.worker_id == 'w2' else '')
    a = run.assign()[0]
    run.intake.take(run.answer(a, worker_id='w2'))
    assert run.told.forgeries == [('w2', f'result for request {a.request_id} not signed with the run key; ignored')]
    run.intake.take(run.answer(a))  # the request is still open for its worker
    assert run.told.events == [] and a.request_id not in run.scheduler.outstanding


def test_a_malformed_answer_is_ignored_whole_and_its_request_stays_open(tmp_path):
    run = Run(tmp_path)
    a = run.assign()[0]
    bad = run.answer(a)
    bad.results[0].fitness = 99.0
    run.intake.take(bad)
    assert run.told.kinds() == [WorkerEvent.MALFORMED]
    assert 'its episodes sum to' in run.told.events[0][2] and 'the request stays open' in run.told.events[0][2]
    assert a.request_id in run.scheduler.outstanding
    run.intake.take(run.answer(a))
    assert a.request_id not in run.scheduler.outstanding


def test_another_runs_traffic_is_dropped_and_our_request_answered_as_another_run_is_malformed(tmp_path):
    run = Run(tmp_path)
    a = run.assign()[0]
    run.intake.take(run.answer(a, run_id='other', request_id=a.request_id + 10_000))
    assert run.told.events == []
    run.intake.take(run.answer(a, run_id='other'))
    assert run.told.kinds() == [WorkerEvent.MALFORMED] and "answered as run 'other'" in run.told.events[0][2]


def test_a_duplicate_is_late_and_an_answer_from_another_worker_is_refused(tmp_path):
    run = Run(tmp_path)
    a = run.assign()[0]
    run.intake.take(run.answer(a, worker_id='w9'))  # not the worker it was sent to
    run.intake.take(run.answer(a))
    run.intake.take(run.answer(a))  # the same answer again
    kinds = run.told.kinds()
    assert len(kinds) == 2 and kinds[1] == WorkerEvent.LATE_RESULT
    assert kinds[0] in (WorkerEvent.MALFORMED, WorkerEvent.LATE_RESULT)


def test_an_error_answer_is_retried_elsewhere_and_max_attempts_stops_the_run(tmp_path):
    run = Run(tmp_path, max_attempts=2)
    failed, other = run.assign()
    run.intake.take(run.answer(failed, status=Fitness.STATUS_FAILED))
    run.intake.take(run.answer(other))
    assert run.told.kinds()[0] == WorkerEvent.ERROR_RESULT and 'FAILED: broken; retried' in run.told.events[0][2]
    assert run.intake.failure == ''
    retry = [a for a in run.assign() if set(a.indices) & set(failed.indices)]
    assert retry and retry[0].worker_id != failed.worker_id  # another worker gets its episodes
    run.intake.take(run.answer(retry[0], status=Fitness.STATUS_FAILED))
    assert 'failed 2 times (max_attempts' in run.intake.failure and run.intake.failure.endswith(', resume')
    assert run.completed == []


@pytest.mark.parametrize('fraction', [0.3, 1.0])
def test_verified_episodes_are_chosen_by_hash_and_count_once_two_workers_agree(tmp_path, fraction):
    run = Run(tmp_path, verify_fraction=fraction)
    units = range(POPULATION * run.shape.episodes)
    chosen = [u for u in units if run.intake.to_check(u)]
    same_run = Run(tmp_path / 'again', verify_fraction=fraction).intake
    assert chosen == [u for u in units if same_run.to_check(u)]
    other_run = Run(tmp_path / 'other', verify_fraction=fraction, run_id='other').intake
    assert (chosen != [u for u in units if other_run.to_check(u)]) == (fraction < 1.0)
    assert 0 < len(chosen) <= len(units) and (len(chosen) == len(units)) == (fraction == 1.0)
    for _ in range(3):  # first evaluations, then their repetitions on the other worker
        for a in run.assign():
            run.intake.take(run.answer(a))
    assert len(run.completed) == 1 and run.intake.checked == len(chosen) and run.intake.failure == ''


def test_two_workers_that_disagree_on_a_verified_episode_stop_the_run(tmp_path):
    run = Run(tmp_path, verify_fraction=1.0)
    for a in run.assign():
        run.intake.take(run.answer(a))
    repeats = run.assign()
    assert repeats and all(a.worker_id in ('w1', 'w2') for a in repeats)
    run.intake.take(run.answer(repeats[0], e1=2.0))
    assert 'evaluated differently' in run.intake.failure and run.completed == []
