"""A distributed run's bookkeeping without ROS: Evolution over a RunStore, fed fitness in any order, resumed."""

from __future__ import annotations

import numpy as np
import pytest

from ebts_ga.core import evolve
from ebts_ga.core.evaluation_archive import EvaluationSkipping
from ebts_ga.run.config import resolve_run_config
from ebts_ga.run.evolution import Evolution
from ebts_ga.run.store import RunStore

GENERATIONS = 6


def fitness_of(genome: np.ndarray) -> float:
    """A made-up fitness, a pure function of the genome (ones in the first half count double)."""
    half = len(genome) // 2
    return float(2 * genome[:half].sum() + genome[half:].sum())


def config(run_id: str = 'r'):
    return resolve_run_config(task='collective', agents=2, generations=GENERATIONS, seed=4, run_id=run_id)


def feed(evolution: Evolution, until: int, order) -> list:
    """Answer every asked genome of each generation (in ``order`` of their indices) until ``until`` are complete."""
    completed = []
    while not evolution.done and evolution.ga.generation + 1 < until:
        evolution.start_batch()
        batch = evolution.ga.ask()
        for index in order([int(i) for i in evolution.ga.missing]):
            done = evolution.report(index, fitness_of(batch[index]), [1] * 32, answer=('answer', index))
            if done is not None:
                evolution.save(done)
                completed.append(done)
    return completed


def test_fitness_reported_in_any_order_gives_the_cores_in_process_history(tmp_path):
    store = RunStore.create(tmp_path, config())
    completed = feed(Evolution(store), GENERATIONS, order=lambda indices: list(reversed(indices)))
    expected = evolve(lambda batch: [fitness_of(g) for g in batch], store.config.ga, GENERATIONS)
    assert [c.record for c in completed] == expected.history
    assert store.history() == expected.history
    assert completed[-1].best_fitness == expected.best()[1]
    assert completed[0].answers[0] == ('answer', 0)  # the answers that counted are kept, by index, for the record


def end_session(store: RunStore) -> None:
    """What a coordinator's exit does to its store: the bag closed, the run's lock released."""
    store.bag.close()
    store.lock.release()


def test_a_run_resumed_from_its_store_continues_as_if_uninterrupted(tmp_path):
    whole = RunStore.create(tmp_path / 'whole', config())
    feed(Evolution(whole), GENERATIONS, order=list)
    end_session(whole)
    cut = RunStore.create(tmp_path / 'cut', config())
    feed(Evolution(cut), 3, order=list)
    end_session(cut)
    store = RunStore.resume(cut.directory)
    resumed = Evolution(store)
    assert resumed.next_generation == 3
    feed(resumed, GENERATIONS, order=lambda indices: indices[::-1])
    assert store.history() == whole.history()
    assert resumed.ga.best()[1] == Evolution(RunStore.resume(whole.directory)).ga.best()[1]


def test_a_genome_reported_twice_counts_once_and_a_generation_completes_only_when_every_genome_is_in(tmp_path):
    evolution = Evolution(RunStore.create(tmp_path, config()))
    plan = evolution.start_batch()
    assert plan is not None and sorted(plan.simulate) == list(range(10))  # skipping off: every episode simulated
    assert evolution.start_batch() is None  # a generation is in flight
    batch = evolution.ga.ask()
    assert evolution.report(0, fitness_of(batch[0]), [1] * 32, 'first') is None
    assert evolution.report(0, 1e9, [1] * 32, 'again') is None  # ignored: the first answer counts
    done = None
    for index in range(1, 10):
        done = evolution.report(index, fitness_of(batch[index]), [1] * 32, index)
    assert done is not None and done.record.generation == 0
    assert done.best_fitness == max(fitness_of(g) for g in batch)
    assert done.answers[0] == 'first'


def test_skipping_counts_simulated_genomes_and_episodes_and_refilled_episodes_are_not_counted():
    skipping = EvaluationSkipping(2, rows=4, actuator_bits=1, skip=True, simulations=5, simulated_episodes=9)
    genome = np.array([0, 1, 1, 0], dtype=np.uint8)
    skipping.remember(genome, 0, [1, 0, 0, 0], generation=0, index=0, payload='old')  # a resumed run's record
    assert (skipping.simulations, skipping.simulated_episodes) == (5, 9)
    skipping.simulated(genome, 1, 3, [(1, [0, 1, 0, 0], 'new')])
    assert (skipping.simulations, skipping.simulated_episodes) == (6, 10)
    # differs from the archived genome only on rows its episodes did not use: both episodes reused
    other = np.array([0, 1, 0, 1], dtype=np.uint8)
    plan = skipping.plan(other[None, :], [0])
    assert plan.simulate == {} and {e: m.payload for e, m in plan.reused[0].items()} == {0: 'old', 1: 'new'}
    # differs on row 1, which episode 1 used: that episode is simulated again
    changed = np.array([0, 0, 1, 0], dtype=np.uint8)
    plan = skipping.plan(changed[None, :], [0])
    assert plan.simulate == {0: [1]} and set(plan.reused[0]) == {0}


@pytest.mark.parametrize('skip', [True, False])
def test_without_skipping_every_episode_is_planned_and_nothing_is_archived(skip):
    skipping = EvaluationSkipping(3, rows=4, actuator_bits=1, skip=skip)
    genome = np.array([1, 1, 1, 1], dtype=np.uint8)
    skipping.simulated(genome, 0, 0, [(e, [1, 1, 1, 1], e) for e in range(3)])
    plan = skipping.plan(genome[None, :], [0])
    assert plan.simulate == ({} if skip else {0: [0, 1, 2]})
    assert skipping.simulated_episodes == 3
