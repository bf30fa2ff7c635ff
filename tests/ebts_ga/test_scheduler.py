"""The scheduler's handling of failures: retries elsewhere, rejections explained (no ROS, clock passed in)."""

from __future__ import annotations

import math

import pytest

from ebts_ga.run.scheduler import SPEED_BAND, Attempt, Scheduler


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


def test_a_request_that_times_out_goes_to_another_worker_and_counts_as_no_attempt():
    s = Scheduler(max_batch=64, request_timeout=5.0, heartbeat_timeout=1e9)
    for w in ('a', 'b'):
        s.heartbeat(w, True, 0.0)
    s.start_generation(3, list(range(4)))
    first = {a.worker_id: a for a in s.assign(0.0)}
    s.answer(first['a'].request_id, 'a')
    for index in first['a'].indices:
        s.done(index)
    events = s.expire_overdue(6.0)  # b's request is overdue: b heartbeats, but answers nothing that fits
    assert [t.request_id for t in events.timed_out] == [first['b'].request_id]
    [again] = s.assign(6.0)  # a's share of the two; the other waits for a, not for b, although b is idle
    assert again.worker_id == 'a' and again.indices[0] in first['b'].indices
    s.answer(again.request_id, 'a')
    s.done(again.indices[0])
    assert [(x.worker_id, x.indices) for x in s.assign(7.0)] == [('a', [i for i in first['b'].indices[1:]])]
    assert s.failed(first['b'].indices[0], 'a', 'FAILED: x') == [Attempt('a', 'FAILED: x')]  # the timeout: none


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
    assert s.awaited(rb, 'b') is s.awaited(rb, 'b') is not None and s.awaited(rb, 'a') is None  # peeking keeps it
    assert s.answer(rb, 'b') is not None and s.awaited(rb, 'b') is None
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


def measured_scheduler(rates: dict[str, float | None], **kwargs) -> Scheduler:
    """Workers heard from, each with the rate of one answer (units per second; None: not measured)."""
    s = Scheduler(max_batch=1000, **kwargs)
    for w, rate in rates.items():
        s.heartbeat(w, True, 0.0)
        if rate is not None:
            s.measured(w, 40, 40 / rate)
    return s


def shares_of(s: Scheduler, units: int) -> dict[str, int]:
    s.start_generation(s.generation + 1, list(range(units)))
    made = s.assign(0.0)
    assert sorted(u for a in made for u in a.indices) == list(range(units))  # every unit once
    return {a.worker_id: len(a.indices) for a in made}


def test_shares_follow_the_workers_rates_and_an_unmeasured_worker_counts_as_their_mean():
    assert shares_of(measured_scheduler({'a': 40.0, 'b': 20.0}), 60) == {'a': 40, 'b': 20}
    assert shares_of(measured_scheduler({'a': 30.0, 'b': 10.0, 'c': None}), 60) == {'a': 30, 'b': 10, 'c': 20}
    assert shares_of(measured_scheduler({'a': 40.0, 'b': 20.0}, share_by_speed=False), 60) == {'a': 30, 'b': 30}
    assert shares_of(measured_scheduler({'a': None, 'b': None}), 61) == {'a': 31, 'b': 30}


def test_rates_within_the_speed_band_are_taken_as_equal():
    assert SPEED_BAND == 0.15
    assert shares_of(measured_scheduler({'a': 22.0, 'b': 20.0}), 80) == {'a': 40, 'b': 40}  # 10 %: noise
    assert shares_of(measured_scheduler({'a': 20.0, 'b': 22.0, 'c': 21.0}), 90) == {'a': 30, 'b': 30, 'c': 30}
    assert shares_of(measured_scheduler({'a': 24.0, 'b': 20.0}), 88) == {'a': 48, 'b': 40}  # 20 %: speed


def test_a_rate_is_smoothed_and_a_time_that_is_no_time_is_ignored():
    s = measured_scheduler({'a': 20.0, 'b': 20.0})
    s.measured('b', 40, 4.0)  # 10 units/s: half way from 20, to 15
    assert shares_of(s, 70) == {'a': 40, 'b': 30}
    for seconds in (0.0, -1.0, math.nan, math.inf):
        s.measured('a', 40, seconds)
    s.measured('a', 0, 1.0)
    s.measured('stranger', 40, 1.0)
    assert shares_of(s, 70) == {'a': 40, 'b': 30}


def test_a_worker_once_measured_slow_still_gets_a_unit_to_be_measured_again():
    assert shares_of(measured_scheduler({'a': 10_000.0, 'b': 1.0}), 40) == {'a': 39, 'b': 1}


def simulate_generations(speeds: dict[str, float], fixed_units: float, generations: int) -> list[dict[str, int]]:
    """Shares over generations of 80 units where a batch of k units takes (fixed_units + k) / speed seconds."""
    s = measured_scheduler(dict.fromkeys(speeds, None))
    history = []
    for _ in range(generations):
        shares = shares_of(s, 80)
        for w, k in shares.items():
            s.measured(w, k, (fixed_units + k) / speeds[w])
        history.append(shares)
    return history


def test_shares_settle_where_workers_finish_together_even_with_work_per_batch_whatever_its_size():
    equal = simulate_generations({'a': 1.0, 'b': 1.0}, fixed_units=4.0, generations=12)
    assert all(h == {'a': 40, 'b': 40} for h in equal)  # equal speeds: equal shares from the start, and they stay
    uneven = simulate_generations({'a': 2.0, 'b': 1.0}, fixed_units=4.0, generations=12)
    assert uneven[0] == {'a': 40, 'b': 40}
    a, b = uneven[-1]['a'], uneven[-1]['b']
    assert abs((4.0 + a) / 2.0 - (4.0 + b) / 1.0) <= 1.0  # they finish within one unit's time of each other
    assert (a, b) in {(54, 26), (55, 25)}  # (4 + a) / 2 = 4 + b at a = 54.7: not 2:1, the fixed part counts
