"""Exact evaluation skipping: agreeing on the used rows means the identical evaluation, so skipping changes nothing."""

from __future__ import annotations

import struct

import numpy as np
import pybullet as pb
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ebts_ga.core import evolve
from ebts_ga.run.config import resolve_run_config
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


def episode_bits(e) -> tuple:
    return (
        e.episode,
        struct.pack('<d', e.e1),
        struct.pack('<d', e.e2),
        e.delivery_frame,
        struct.pack('<d', e.final_distance),
    )


@settings(max_examples=6)
@given(task=st.sampled_from(sorted(TASKS)), seed=st.integers(0, 2**32 - 1), episode=st.integers(0, 7))
def test_a_genome_that_agrees_on_the_rows_one_episode_used_has_that_episode_identically(
    evaluators, task, seed, episode
):
    evaluator = evaluators[task]
    spec = evaluator.spec
    rng = np.random.default_rng(seed)
    a = rng.integers(0, 2, spec.genome_length, dtype=np.uint8)
    first = evaluator.evaluate_episodes([a], [[episode]])
    used = first.episode_usage[0][0] > 0
    b = rng.integers(0, 2, spec.genome_length, dtype=np.uint8).reshape(spec.rows, spec.m)
    b[used] = a.reshape(spec.rows, spec.m)[used]  # a random genome, given the rows a's episode used
    assert not used.all()
    others = rng.integers(0, 2, (2, spec.genome_length), dtype=np.uint8)
    whole = evaluator.evaluate(np.concatenate([others, b.reshape(1, -1)]))  # every episode, another slot
    assert episode_bits(whole.evaluations[2].episodes[episode]) == episode_bits(first.evaluations[0].episodes[0])
    assert np.array_equal(whole.episode_usage[2][episode], first.episode_usage[0][0])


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


def bodies_in(client: int) -> int:
    """Bodies the physics server holds (ids count up from 0; the client's own count misses batch-made ones)."""
    count = 0
    while True:
        try:
            pb.getBasePositionAndOrientation(count, physicsClientId=client)
        except pb.error:
            return count
        count += 1


@pytest.mark.parametrize(('task', 'agents', 'bodies_per_arena'), [('collective', 4, 6), ('hand', 4, 2)])
def test_each_batch_runs_in_a_new_world_of_its_own_arenas_and_evaluates_as_in_a_new_evaluator(
    task, agents, bodies_per_arena
):
    """A world carries its history, and steps every body it holds: a small batch after a large one gets a world of
    its own arenas alone (walls, robots and object; or fingers and object), and the bits a new evaluator gives."""
    used = make_evaluator(task, agents, {})
    try:
        rng = np.random.default_rng(3)
        genomes = rng.integers(0, 2, (12, used.spec.genome_length), dtype=np.uint8)
        used.evaluate(genomes)  # 96 arenas
        small = used.evaluate(genomes[:2])  # 16 arenas
        assert bodies_in(used.world.client) == 16 * bodies_per_arena
        used.evaluate(genomes[:7])
        again = used.evaluate(genomes[:2])
    finally:
        used.close()
    new = make_evaluator(task, agents, {})
    try:
        first = new.evaluate(genomes[:2])
    finally:
        new.close()
    for batch in (small, again):
        assert [bits_of(e, u) for e, u in zip(batch.evaluations, batch.row_usage, strict=True)] == [
            bits_of(e, u) for e, u in zip(first.evaluations, first.row_usage, strict=True)
        ]


@pytest.mark.parametrize(('task', 'agents', 'bodies_per_arena'), [('collective', 4, 6), ('hand', 4, 2)])
def test_a_world_built_ahead_serves_a_batch_of_its_size_and_changes_no_bit(task, agents, bodies_per_arena):
    """prepare builds the next batch's world while a worker waits: a batch of that size runs in it, one of another
    size makes its own, and both give the bits a new evaluator gives."""
    new = make_evaluator(task, agents, {})
    genomes = np.random.default_rng(5).integers(0, 2, (12, new.spec.genome_length))
    try:
        first = new.evaluate(genomes[:2])
    finally:
        new.close()
    used = make_evaluator(task, agents, {})
    try:
        used.evaluate(genomes[2:7])
        used.prepare(16)
        ahead = used.world
        assert bodies_in(ahead.client) == 16 * bodies_per_arena  # built before the batch came
        fitted = used.evaluate(genomes[:2])  # 16 arenas
        assert used.world is ahead
        used.prepare(24)
        other = used.evaluate(genomes[:2])
        assert bodies_in(used.world.client) == 16 * bodies_per_arena
    finally:
        used.close()
    for batch in (fitted, other):
        assert [bits_of(e, u) for e, u in zip(batch.evaluations, batch.row_usage, strict=True)] == [
            bits_of(e, u) for e, u in zip(first.evaluations, first.row_usage, strict=True)
        ]


class Recording(SkippingFitness):
    """Keeps the genomes it did not simulate on every episode and the fitness it gave them."""

    def __init__(self, evaluator):
        super().__init__(evaluator, skip=True)
        self.reused: list[tuple[np.ndarray, float]] = []
        self.partly = 0  # genomes simulated on some of their episodes only

    def __call__(self, genomes):
        episodes_before = self.simulated_episodes
        plan = self.skipping.plan(genomes, range(len(genomes)))
        fitness = super().__call__(genomes)
        assert self.simulated_episodes - episodes_before == sum(len(e) for e in plan.simulate.values())
        self.reused += [(genomes[i], fitness[i]) for i in plan.reused]
        self.partly += len(set(plan.reused) & set(plan.simulate))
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
        assert skipping.reused and skipping.partly, (task, seed)  # skipping happened, of whole genomes and episodes
        genomes = np.array([g for g, _ in skipping.reused])
        given_fitness = np.array([f for _, f in skipping.reused])
        # simulated in a world of its own: the check's large batch would leave the shared world with many idle
        # arena slots, which every later (small) batch of the next seeds would step too
        check = make_evaluator(task, TASKS[task], {})
        try:
            simulated = np.array([e.fitness for e in check.evaluate(genomes).evaluations])
        finally:
            check.close()
        assert given_fitness.tobytes() == simulated.tobytes(), (task, seed)
