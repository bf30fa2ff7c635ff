"""Exact evaluation skipping: agreeing on the used rows means the identical evaluation, so skipping changes nothing."""

from __future__ import annotations

import struct

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ebts_ga.core import evolve
from ebts_ga.run_config import resolve_run_config
from ebts_sim.evaluators import make_evaluator
from ebts_sim.local_evolution import SkippingFitness

TASKS = {'collective': 2, 'hand': 2}


@pytest.fixture(scope='module')
def evaluators():
    made = {task: make_evaluator(task, agents, {}) for task, agents in TASKS.items()}
    yield made
    for e in made.values():
        e.close()


def bits_of(evaluation, usage) -> tuple:
    """Every number of an evaluation by its bits."""
    episodes = tuple(
        (
            e.episode,
            struct.pack('<d', e.e1),
            struct.pack('<d', e.e2),
            e.delivery_frame,
            struct.pack('<d', e.final_distance),
        )
        for e in evaluation.episodes
    )
    return struct.pack('<d', evaluation.fitness), episodes, tuple(int(u) for u in usage)


@settings(max_examples=6)
@given(task=st.sampled_from(sorted(TASKS)), seed=st.integers(0, 2**32 - 1), slot=st.integers(0, 3))
def test_a_genome_that_agrees_on_the_used_rows_of_another_evaluates_identically(evaluators, task, seed, slot):
    evaluator = evaluators[task]
    spec = evaluator.spec
    rng = np.random.default_rng(seed)
    a = rng.integers(0, 2, spec.genome_length, dtype=np.uint8)
    first = evaluator.evaluate([a])
    used = np.asarray(first.row_usage[0]) > 0
    b = rng.integers(0, 2, spec.genome_length, dtype=np.uint8).reshape(spec.rows, spec.m)
    b[used] = a.reshape(spec.rows, spec.m)[used]  # a random genome, given a's used rows
    b = b.reshape(-1)
    assert not used.all()  # some rows were free to differ
    # b in another arena slot of a bigger batch
    others = rng.integers(0, 2, (3, spec.genome_length), dtype=np.uint8)
    batch = np.concatenate([others[:slot], b[None], others[slot:]])
    second = evaluator.evaluate(batch)
    assert bits_of(second.evaluations[slot], second.row_usage[slot]) == bits_of(
        first.evaluations[0], first.row_usage[0]
    )


@pytest.mark.parametrize(('task', 'agents'), [('collective', 2), ('collective', 4), ('hand', 4)])
def test_an_evaluation_is_bit_identical_in_any_arena_slot(task, agents):
    """Skipping and "same result whatever the workers" rest on it.

    With arena planes at z = 0, 4, 8, ... the all-ones collective table with
    2 robots scored differently in the last bits at slots 0..7 and 40..47;
    planes in one binade fixed it (ebts_sim.layered_world).
    """
    evaluator = make_evaluator(task, agents, {})
    try:
        length = evaluator.spec.genome_length
        rng = np.random.default_rng(7)
        genomes = [np.ones(length, np.uint8)] + [rng.integers(0, 2, length, dtype=np.uint8) for _ in range(3)]
        others = rng.integers(0, 2, (5, length), dtype=np.uint8)
        for genome in genomes:
            alone = evaluator.evaluate([genome])
            later = evaluator.evaluate(np.concatenate([others, genome[None]]))  # its episodes in slots 40..47
            assert bits_of(later.evaluations[5], later.row_usage[5]) == bits_of(
                alone.evaluations[0], alone.row_usage[0]
            )
    finally:
        evaluator.close()


class Recording(SkippingFitness):
    """Keeps the genomes it did not simulate and the fitness it gave them."""

    def __init__(self, evaluator):
        super().__init__(evaluator, skip=True)
        self.reused: list[tuple[np.ndarray, float]] = []

    def __call__(self, genomes):
        simulated_before = self.simulations
        matched = [self.archive.match(g) is not None for g in genomes]
        fitness = super().__call__(genomes)
        assert self.simulations - simulated_before == len(genomes) - sum(matched)
        self.reused += [(g, f) for g, f, m in zip(genomes, fitness, matched, strict=True) if m]
        return fitness


@pytest.mark.parametrize(('task', 'generations'), [('collective', 10), ('hand', 6)])
def test_every_fitness_of_every_generation_is_the_simulated_one_for_three_seeds(evaluators, task, generations):
    """With skipping on, every fitness equals (bit for bit) the simulation that skipping off runs.

    The simulated ones are simulations; each reused one is simulated here too and compared.
    """
    evaluator = evaluators[task]
    for seed in (1, 2, 3):
        config = resolve_run_config(task=task, agents=TASKS[task], generations=generations, population=6, seed=seed)
        skipping = Recording(evaluator)
        evolve(skipping, config.ga, generations)
        assert skipping.reused, (task, seed)  # skipping happened
        genomes = np.array([g for g, _ in skipping.reused])
        given_fitness = np.array([f for _, f in skipping.reused])
        simulated = np.array([e.fitness for e in evaluator.evaluate(genomes).evaluations])
        assert given_fitness.tobytes() == simulated.tobytes(), (task, seed)
