"""Genetic operators: crossover keeps loci, mutation rates, the roulette wheel."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ebts_ga.core.operators import (
    bit_flip_mutation,
    crossover,
    multi_point_crossover,
    one_point_crossover,
    rank_best_first,
    roulette_select,
    uniform_crossover,
)


def parents(seed, pairs=8, length=64):
    rng = np.random.default_rng(seed)
    return rng.integers(0, 2, (pairs, length), dtype=np.uint8), rng.integers(0, 2, (pairs, length), dtype=np.uint8)


@given(st.integers(0, 2**32 - 1))
def test_uniform_crossover_keeps_each_locus_pair(seed):
    a, b = parents(seed)
    c, d = uniform_crossover(a, b, np.random.default_rng(seed))
    # at every locus the children hold the parents' two bits, possibly swapped
    assert np.array_equal(np.minimum(c, d), np.minimum(a, b))
    assert np.array_equal(np.maximum(c, d), np.maximum(a, b))
    assert np.array_equal(c + d, a + b)


def test_uniform_crossover_swaps_about_half_the_loci():
    a = np.zeros((100, 256), dtype=np.uint8)
    b = np.ones((100, 256), dtype=np.uint8)
    c, _ = uniform_crossover(a, b, np.random.default_rng(0))
    share = c.mean()
    assert 0.47 < share < 0.53


@given(st.integers(0, 2**32 - 1), st.integers(1, 5))
def test_point_crossovers_swap_whole_segments(seed, points):
    a = np.zeros((6, 40), dtype=np.uint8)
    b = np.ones((6, 40), dtype=np.uint8)
    rng = np.random.default_rng(seed)
    c, d = one_point_crossover(a, b, rng) if points == 1 else multi_point_crossover(a, b, rng, points)
    assert np.array_equal(c + d, a + b)
    for child in c:
        changes = np.count_nonzero(np.diff(child.astype(int)))
        assert changes == points  # one switch per cut point
        assert child[0] == 0  # the first segment stays with its parent


def test_crossover_rate_zero_copies_parents():
    a, b = parents(1)
    c, d = crossover(a, b, 'uniform', 0.0, np.random.default_rng(0))
    assert np.array_equal(c, a) and np.array_equal(d, b)
    with pytest.raises(ValueError):
        crossover(a, b, 'two_headed', 1.0, np.random.default_rng(0))


@settings(max_examples=20)
@given(st.integers(0, 2**32 - 1), st.sampled_from([0.001, 0.01, 0.1, 0.5]))
def test_mutation_count_is_within_binomial_bounds(seed, rate):
    genomes = np.random.default_rng(seed).integers(0, 2, (200, 256), dtype=np.uint8)
    mutated = bit_flip_mutation(genomes, rate, np.random.default_rng(seed + 1))
    flips = int(np.count_nonzero(mutated != genomes))
    trials = genomes.size
    mean, sd = trials * rate, np.sqrt(trials * rate * (1 - rate))
    assert abs(flips - mean) <= 6 * sd
    assert mutated is not genomes and set(np.unique(mutated)) <= {0, 1}


def test_mutation_rate_zero_and_one():
    g = np.random.default_rng(0).integers(0, 2, (4, 32), dtype=np.uint8)
    assert np.array_equal(bit_flip_mutation(g, 0.0, np.random.default_rng(1)), g)
    assert np.array_equal(bit_flip_mutation(g, 1.0, np.random.default_rng(1)), 1 - g)


def test_roulette_is_proportional_to_fitness():
    fitness = np.array([1.0, 2.0, 3.0, 4.0])
    picks = roulette_select(fitness, 100_000, np.random.default_rng(0))
    share = np.bincount(picks, minlength=4) / picks.size
    assert np.allclose(share, fitness / fitness.sum(), atol=0.01)


def test_roulette_never_picks_unusable_or_zero_fitness():
    fitness = np.array([np.nan, 5.0, np.inf, -3.0, 0.0, 1.0])
    picks = roulette_select(fitness, 20_000, np.random.default_rng(0))
    assert set(np.unique(picks)) == {1, 5}


def test_roulette_is_flat_over_usable_when_all_fitness_is_zero():
    fitness = np.array([0.0, 0.0, np.nan, 0.0])
    picks = roulette_select(fitness, 30_000, np.random.default_rng(0))
    counts = np.bincount(picks, minlength=4)
    assert counts[2] == 0 and np.allclose(counts[[0, 1, 3]] / 30_000, 1 / 3, atol=0.02)
    everyone_bad = roulette_select(np.array([np.nan, -1.0]), 1000, np.random.default_rng(0))
    assert set(np.unique(everyone_bad)) == {0, 1}


def test_ranking_puts_unusable_last_and_keeps_ties_in_order():
    order = rank_best_first(np.array([3.0, np.nan, 5.0, -1.0, 3.0, np.inf]))
    assert list(order[:3]) == [2, 0, 4]
    assert set(order[3:]) == {1, 3, 5}
