"""The scheduler's handling of failures: retries elsewhere, rejections explained (no ROS, clock passed in)."""

from __future__ import annotations

import pytest

from ebts_ga.scheduler import Scheduler


def scheduler_with(*workers: str) -> Scheduler:
    s = Scheduler(max_batch=64)
    for w in workers:
        s.heartbeat(w, True, 0.0)
    s.start_generation(3, list(range(4)))
    return s


def test_a_failed_genome_goes_to_a_worker_that_has_not_failed_it():
    s = scheduler_with('a', 'b')
    first = {a.worker_id: a for a in s.assign(0.0)}
    assert first['a'].indices == [0, 1] and first['b'].indices == [2, 3]
    assert s.answer(first['a'].request_id, 'a') is first['a']
    s.done(0)
    assert [x.worker_id for x in s.failed(1, 'a', 'FAILED: boom')] == ['a']
    assert s.assign(0.0) == []  # 1 waits for b, which is busy; a is idle but failed it
    assert s.answer(first['b'].request_id, 'b') is first['b']
    s.done(2)
    s.done(3)
    [retry] = s.assign(0.0)
    assert (retry.worker_id, retry.indices) == ('b', [1])


def test_when_every_live_worker_failed_a_genome_it_is_tried_again_and_attempts_add_up():
    s = scheduler_with('a')
    [a] = s.assign(0.0)
    s.answer(a.request_id, 'a')
    for index in (0, 2, 3):
        s.done(index)
    s.failed(1, 'a', 'FAILED: one')
    [again] = s.assign(0.0)
    assert (again.worker_id, again.indices) == ('a', [1])
    s.answer(again.request_id, 'a')
    assert [x.reason for x in s.failed(1, 'a', 'FAILED: two')] == ['FAILED: one', 'FAILED: two']
    s.start_generation(4, [0])  # a new generation starts with a clean slate
    assert [x.reason for x in s.failed(0, 'a', 'x')] == ['x']


def test_a_worker_that_lacks_the_run_gets_work_again_once_it_holds_it():
    s = scheduler_with('a')
    s.lacks_run('a')
    assert s.assign(0.0) == []
    s.heartbeat('a', True, 0.1)
    assert [x.indices for x in s.assign(0.1)] == [[0, 1, 2, 3]]


def test_every_answer_not_taken_says_why():
    s = scheduler_with('a', 'b')
    first = {a.worker_id: a for a in s.assign(0.0)}
    ra, rb = first['a'].request_id, first['b'].request_id
    assert s.answer(ra, 'b') is None
    wrong = s.rejection(ra, 'b')
    assert wrong.malformed and f'answers request {ra}, which was sent to a' == wrong.detail
    s.answer(ra, 'a')
    assert s.answer(ra, 'a') is None
    assert not s.rejection(ra, 'a').malformed and 'duplicate' in s.rejection(ra, 'a').detail
    s.answer(rb, 'b')
    s.rejected(rb)
    assert 'answered malformed first' in s.rejection(rb, 'b').detail
    assert 'not one this coordinator awaits' in s.rejection(12345, 'a').detail


def test_a_genome_to_check_goes_only_to_another_worker_even_when_it_waits():
    s = scheduler_with('a', 'b')
    first = {a.worker_id: a for a in s.assign(0.0)}
    s.answer(first['a'].request_id, 'a')
    s.done(1)
    s.check_elsewhere(0, 'a')  # genome 0 evaluated by a: b must repeat it
    assert s.assign(0.0) == []  # a is idle, b busy: 0 waits for b
    s.answer(first['b'].request_id, 'b')
    s.done(2)
    s.done(3)
    [check] = s.assign(0.0)
    assert (check.worker_id, check.indices) == ('b', [0])
    s.start_generation(4, [0])  # a new generation forgets the checks
    assert [a.worker_id for a in s.assign(0.0)] == ['a']


@pytest.mark.parametrize('workers', [2, 3])
def test_shares_hold_some_episodes_of_every_genome_and_some_genomes_of_every_episode(workers):
    genomes, episodes = 10, 8
    s = Scheduler(max_batch=1000, row=episodes)
    for w in range(workers):
        s.heartbeat(f'w{w}', True, 0.0)
    s.start_generation(0, list(range(genomes * episodes)))
    shares = [a.indices for a in s.assign(0.0)]
    assert sorted(u for share in shares for u in share) == list(range(genomes * episodes))
    assert max(map(len, shares)) - min(map(len, shares)) <= 1
    for share in shares:
        held = [divmod(u, episodes) for u in share]
        assert {g for g, _ in held} == set(range(genomes))  # not whole genomes: a genome's episodes are spread
        assert {e for _, e in held} == set(range(episodes))  # and an episode's genomes
