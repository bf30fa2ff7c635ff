"""Every field of a worker's answer is checked against its request and the run's task."""

from __future__ import annotations

import math

import pytest

from ebts_ga.answers import AnswerShape, MalformedAnswerError, check_results, result_difference
from ebts_ga.run_config import resolve_run_config
from ebts_msgs.msg import EpisodeResult, Fitness

SHAPE = AnswerShape.of(resolve_run_config(task='collective', agents=2, seed=1))


def entry(index: int, e1: float = 1.5, status: int = Fitness.STATUS_OK) -> Fitness:
    f = Fitness(generation=2, index=index, status=status)
    f.episodes = [EpisodeResult(episode=e, e1=e1, e2=0.25) for e in range(8)]
    f.fitness = sum(e.e1 + e.e2 for e in f.episodes)
    f.row_usage = [135] * 32
    return f


def test_the_shape_comes_from_the_task():
    assert SHAPE == AnswerShape(episodes=8, rows=32, usage_total=2 * 270 * 8)
    hand = AnswerShape.of(resolve_run_config(task='hand', agents=4, seed=1))
    assert hand == AnswerShape(episodes=8, rows=64, usage_total=4 * 270 * 8)


def test_a_fitness_the_task_computed_as_nan_is_well_formed_and_an_error_status_needs_no_detail():
    nan = entry(5, e1=math.nan)
    failed = Fitness(generation=2, index=6, status=Fitness.STATUS_FAILED, fitness=math.nan, error='x')
    check_results([nan, failed], 2, [5, 6], SHAPE)


@pytest.mark.parametrize(
    ('spoil', 'said'),
    [
        (lambda r: r.pop(), '1 results for 2 genomes'),
        (lambda r: setattr(r[1], 'index', 9), 'result 1 is for generation 2 genome 9'),
        (lambda r: setattr(r[0], 'generation', 1), 'result 0 is for generation 1 genome 5'),
        (lambda r: setattr(r[0], 'status', 5), 'unknown status 5'),
        (lambda r: setattr(r[0], 'episodes', r[0].episodes[:7]), 'has episodes [0, 1, 2, 3, 4, 5, 6]'),
        (lambda r: setattr(r[1], 'fitness', 99.0), 'has fitness 99.0, its episodes sum to 14.0'),
        (lambda r: setattr(r[0], 'row_usage', [135] * 31), 'has 31 row-usage counts, the table has 32 rows'),
        (lambda r: setattr(r[0], 'row_usage', [136] * 32), 'counts 4352 row lookups, an evaluation makes 4320'),
    ],
)
def test_each_misfit_is_named(spoil, said):
    results = [entry(5), entry(6)]
    spoil(results)
    with pytest.raises(MalformedAnswerError, match=r'^.*' + said.replace('[', r'\[').replace(']', r'\]')):
        check_results(results, 2, [5, 6], SHAPE)


def test_two_evaluations_differ_by_their_first_field_that_is_not_bit_identical():
    a, b = entry(0), entry(0)
    assert result_difference(a, b) == ''
    b.episodes[2].e2 = 0.25000000000000006
    b.fitness = a.fitness  # the fitness agrees; the episode does not
    assert result_difference(a, b) == 'episode 2 e2 0.25 against 0.25000000000000006'
    c = entry(0)
    c.row_usage[7] += 1
    assert result_difference(a, c) == 'row 7 used 135 against 136 times'
    nan_a, nan_b = entry(0, e1=math.nan), entry(0, e1=math.nan)
    assert result_difference(nan_a, nan_b) == ''  # NaN is NaN, bit for bit
    d = entry(0, e1=2.0)
    assert result_difference(a, d).startswith('fitness 14.0 against 18.0')
