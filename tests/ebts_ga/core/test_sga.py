"""The simple GA: the paper's procedure, bad fitness, determinism, resume, progress."""

import itertools
import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ebts_ga.core import GAConfig, SimpleGA, advance, evolve


def onemax(batch):
    return batch.sum(axis=1).astype(float)


def trap4(batch):
    """Concatenated deceptive 4-bit traps: 4 for 1111, else 3 - (ones in the block)."""
    ones = batch.reshape(len(batch), -1, 4).sum(axis=2)
    return np.where(ones == 4, 4, 3 - ones).sum(axis=1).astype(float)


def test_paper_procedure_counts_and_shapes():
    cfg = GAConfig(genome_length=128, population=10, elites=2, mutation_rate=0.01, seed=5)
    ga = SimpleGA(cfg)
    first = ga.ask()
    assert first.shape == (10, 128) and first.dtype == np.uint8
    assert np.array_equal(ga.ask(), first)  # asking again returns the same batch
    ga.tell(onemax(first))
    children = ga.ask()
    assert children.shape == (10, 128)  # N children per generation
    ga.tell(onemax(children))
    assert ga.evaluations == 20 and ga.generation == 1  # elites are not re-evaluated
    assert list(ga.fitness) == sorted(ga.fitness, reverse=True)


def test_next_population_is_best_of_elites_and_children():
    cfg = GAConfig(genome_length=16, population=6, elites=2, seed=1)
    ga = SimpleGA(cfg)
    ga.ask()
    ga.tell(np.arange(6, dtype=float))
    elites = ga.population[:2].copy()
    elite_fitness = ga.fitness[:2].copy()
    children = ga.ask()
    child_fitness = np.array([4.5, 0.0, 0.0, 0.0, 7.0, 0.0])
    ga.tell(child_fitness)
    assert list(ga.fitness) == sorted([*elite_fitness, *child_fitness], reverse=True)[:6]
    assert np.array_equal(ga.population[0], children[4])
    assert np.array_equal(ga.population[1], elites[0])  # 5.0, the best elite


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(1, 3))
def test_the_best_is_never_lost(seed, elites):
    cfg = GAConfig(genome_length=32, population=8, elites=elites, mutation_rate=0.2, seed=seed % 1000)
    noise = np.random.default_rng(seed)
    ga = SimpleGA(cfg)
    best_so_far = -np.inf
    for _ in range(15):
        batch = ga.ask()
        ga.tell(noise.random(len(batch)) * 10)  # arbitrary fitness
        best_so_far = max(best_so_far, float(ga.fitness[0]))
        assert ga.fitness[0] == best_so_far


def test_same_seed_same_history_other_seed_other_history():
    cfg = GAConfig(genome_length=64, population=10, mutation_rate=0.05, seed=11)
    a, b = evolve(onemax, cfg, 40), evolve(onemax, cfg, 40)
    assert a.history == b.history and np.array_equal(a.population, b.population)
    assert a.rng.bit_generator.state == b.rng.bit_generator.state
    c = evolve(onemax, GAConfig(genome_length=64, population=10, mutation_rate=0.05, seed=12), 40)
    assert c.history != a.history


@given(st.integers(0, 2**32 - 1))
@settings(max_examples=10, deadline=None)
def test_fitness_arrival_order_does_not_matter(seed):
    cfg = GAConfig(genome_length=32, population=10, mutation_rate=0.05, seed=3)
    in_order, shuffled = SimpleGA(cfg), SimpleGA(cfg)
    order_rng = np.random.default_rng(seed)
    for _ in range(8):
        batch = in_order.ask()
        assert np.array_equal(batch, shuffled.ask())
        fitness = onemax(batch)
        in_order.tell(fitness)
        done = None
        for i in order_rng.permutation(len(batch)):
            assert done is None
            done = shuffled.report(int(i), fitness[i])
            if done is None:
                assert shuffled.report(int(i), 999.0) is None  # a duplicate answer is ignored
        assert done is not None
    assert in_order.to_dict() == shuffled.to_dict()


def test_a_run_carried_on_equals_one_run_to_the_end_and_a_shorter_one_is_its_prefix():
    cfg = GAConfig(genome_length=48, population=10, mutation_rate=0.03, seed=5)
    whole = evolve(onemax, cfg, 30)
    ga = evolve(onemax, cfg, 12)
    assert ga.history == whole.history[:12]
    assert advance(ga, onemax, 12) is ga and len(ga.history) == 12  # that far already: left as it is
    assert advance(ga, onemax, 30).to_dict() == whole.to_dict()


@pytest.mark.parametrize('cut_mid_batch', [False, True])
def test_resume_equals_uninterrupted(cut_mid_batch):
    cfg = GAConfig(
        genome_length=48, population=10, mutation_rate=0.03, crossover='multi_point', crossover_points=3, seed=21
    )
    whole = evolve(onemax, cfg, 30)
    ga = SimpleGA(cfg)
    for _ in range(12):
        ga.tell(onemax(ga.ask()))
    if cut_mid_batch:
        batch = ga.ask()
        for i in range(4):
            ga.report(i, onemax(batch)[i])
    saved = json.loads(json.dumps(ga.to_dict()))  # through plain JSON, like a file
    resumed = SimpleGA.from_dict(saved)
    if cut_mid_batch:
        assert list(resumed.missing) == list(range(4, 10))
        batch = resumed.ask()
        for i in resumed.missing:
            resumed.report(int(i), onemax(batch)[i])
    while resumed.generation + 1 < 30:
        resumed.tell(onemax(resumed.ask()))
    assert resumed.to_dict() == whole.to_dict()


def test_bad_fitness_never_crashes_never_elite_never_selected():
    cfg = GAConfig(genome_length=32, population=10, elites=2, mutation_rate=0.05, seed=4)
    ga = SimpleGA(cfg)
    rng = np.random.default_rng(0)
    for _ in range(20):
        batch = ga.ask()
        fitness = onemax(batch)
        bad = rng.choice(10, 4, replace=False)
        fitness[bad] = [np.nan, np.inf, -np.inf, -5.0]
        record = ga.tell(fitness)
        assert record.unusable <= 4 and np.isfinite(record.best)
        usable = np.isfinite(ga.fitness) & (ga.fitness >= 0)
        # unusable individuals only ever sit below the usable ones
        assert not np.any(np.diff(usable.astype(int)) > 0)
    all_bad = SimpleGA(cfg)
    for _ in range(2):
        all_bad.ask()
        all_bad.tell(np.full(10, np.nan))  # no usable elite: children fill the population
    assert all_bad.population.shape == (10, 32) and all_bad.history[-1].unusable == 10


def test_onemax_improves_to_near_optimum():
    cfg = GAConfig(genome_length=64, population=20, elites=2, mutation_rate=1 / 64, seed=2)
    ga = evolve(onemax, cfg, 150)
    assert ga.history[0].best < 45
    assert ga.history[-1].best >= 60
    assert all(b.best >= a.best for a, b in itertools.pairwise(ga.history))


def test_deceptive_trap_improves_as_it_should():
    cfg = GAConfig(genome_length=64, population=30, elites=2, mutation_rate=1 / 64, seed=7)
    ga = evolve(trap4, cfg, 200)
    start, end = ga.history[0].best, ga.history[-1].best
    # 16 blocks: the deceptive attractor 0000 gives 3 per block (48), the optimum 1111 gives 4 (64)
    assert start < 40 and end >= 48
    blocks = ga.population[0].reshape(-1, 4).sum(axis=1)
    assert np.all((blocks == 0) | (blocks == 4) | (blocks == 1))  # settled into the trap's basins


def test_config_is_validated():
    with pytest.raises(ValueError, match='elites'):
        GAConfig(genome_length=8, population=4, elites=5)
    with pytest.raises(ValueError, match='mutation_rate'):
        GAConfig(genome_length=8, mutation_rate=1.5)
    with pytest.raises(ValueError, match='crossover'):
        GAConfig(genome_length=8, crossover='sexual')


def test_search_space_accounting_matches_the_paper():
    ga = evolve(onemax, GAConfig(genome_length=128, population=10, mutation_rate=0.01, seed=0), 2000)
    space = ga.search_space()
    assert space.trials == 20_000 and space.tables == 2**128
    assert space.describe() == '2^128 = 3.4e+38 possible tables; 20,000 trials = 5.9e-35 of them'


def test_state_without_history_restores_with_the_history_given_back():
    cfg = GAConfig(genome_length=32, population=10, mutation_rate=0.05, seed=8)
    ga = evolve(onemax, cfg, 12)
    slim = json.loads(json.dumps(ga.to_dict(include_history=False)))
    assert slim['history'] is None
    restored = SimpleGA.from_dict(slim, ga.history + ga.history[:3])  # extra records are dropped
    assert restored.to_dict() == ga.to_dict()
    with pytest.raises(ValueError, match='history'):
        SimpleGA.from_dict(slim, ga.history[:5])
