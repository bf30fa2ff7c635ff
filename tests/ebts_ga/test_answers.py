"""Every field of a worker's answer is checked against its request and the run's task."""

from __future__ import annotations

import math

import pytest

from ebts_ga.run.answers import AnswerShape, MalformedAnswerError, check_results, episode_difference
from ebts_ga.run.config import resolve_run_config
from ebts_msgs.msg import EpisodeResult, Fitness

SHAPE = AnswerShape.of(resolve_run_config(task='collective', agents=2, seed=1))


ALL = list(range(8))
WORK = [(5, ALL), (6, ALL)]


def entry(index: int, e1: float = 1.5, status: int = Fitness.STATUS_OK, episodes: list[int] = ALL) -> Fitness:
    f = Fitness(generation=2, index=index, status=status)
    usage = [0] * 32
    usage[index] = 2 * 270  # every lookup of an episode in one row
    f.episodes = [EpisodeResult(episode=e, e1=e1, e2=0.25, row_usage=usage) for e in episodes]
    f.fitness = sum(e.e1 + e.e2 for e in f.episodes)
    f.row_usage = [u * len(episodes) for u in usage]
    return f


def test_the_shape_comes_from_the_task():
    assert SHAPE == AnswerShape(episodes=8, rows=32, episode_usage=2 * 270, frames=270)
    hand = AnswerShape.of(resolve_run_config(task='hand', agents=4, seed=1))
    assert hand == AnswerShape(episodes=8, rows=64, episode_usage=4 * 270, frames=270)


def test_a_fitness_the_task_computed_as_nan_is_well_formed_and_an_error_status_needs_no_detail():
    nan = entry(5, e1=math.nan)
    failed = Fitness(generation=2, index=6, status=Fitness.STATUS_FAILED, fitness=math.nan, error='x')
    check_results([nan, failed], 2, WORK, SHAPE)


@pytest.mark.parametrize(
    ('spoil', 'said'),
    [
        (lambda r: r.pop(), '1 results for 2 genomes'),
        (lambda r: setattr(r[1], 'index', 9), 'result 1 is for generation 2 genome 9'),
        (lambda r: setattr(r[0], 'generation', 1), 'result 0 is for generation 1 genome 5'),
        (lambda r: setattr(r[0], 'status', 5), 'unknown status 5'),
        (lambda r: setattr(r[0], 'episodes', r[0].episodes[:7]), 'has episodes [0, 1, 2, 3, 4, 5, 6], the request'),
        (lambda r: setattr(r[1], 'fitness', 99.0), 'has fitness 99.0, its episodes sum to 14.0'),
        (lambda r: setattr(r[0].episodes[3], 'row_usage', [1] * 31), 'episode 3 has 31 row-usage counts, the table'),
        (lambda r: setattr(r[0].episodes[3], 'row_usage', [17] * 32), 'episode 3 counts 544 row lookups, an episode'),
        (lambda r: r[0].row_usage.__setitem__(0, 1), 'row usage that is not the sum of its episodes'),
        (lambda r: setattr(r[0].episodes[2], 'grasp_frames', 271), 'episode 2 counts grasp_frames 271, more than 270'),
        (
            lambda r: setattr(r[1].episodes[0], 'obstruction_frames', 541),
            'counts obstruction_frames 541, more than 540',
        ),
    ],
)
def test_each_misfit_is_named(spoil, said):
    results = [entry(5), entry(6)]
    spoil(results)
    with pytest.raises(MalformedAnswerError, match=r'^.*' + said.replace('[', r'\[').replace(']', r'\]')):
        check_results(results, 2, WORK, SHAPE)


def test_an_answer_holds_exactly_the_episodes_asked_for():
    check_results([entry(5, episodes=[1, 4]), entry(6, episodes=[0])], 2, [(5, [1, 4]), (6, [0])], SHAPE)
    with pytest.raises(MalformedAnswerError, match=r'has episodes \[1, 4\], the request asked for \[1, 5\]'):
        check_results([entry(5, episodes=[1, 4])], 2, [(5, [1, 5])], SHAPE)


def test_two_evaluations_of_an_episode_differ_by_their_first_field_that_is_not_bit_identical():
    a, b = entry(0).episodes[2], entry(0).episodes[2]
    assert episode_difference(a, b) == ''
    b.e2 = 0.25000000000000006
    assert episode_difference(a, b) == 'episode 2 e2 0.25 against 0.25000000000000006'
    c = entry(0).episodes[2]
    c.row_usage[7] += 1
    assert episode_difference(a, c) == 'episode 2 row 7 used 0 against 1 times'
    nan_a, nan_b = entry(0, e1=math.nan).episodes[0], entry(0, e1=math.nan).episodes[0]
    assert episode_difference(nan_a, nan_b) == ''  # NaN is NaN, bit for bit
    d = entry(0, e1=2.0).episodes[2]
    assert episode_difference(a, d) == 'episode 2 e1 1.5 against 2.0'
