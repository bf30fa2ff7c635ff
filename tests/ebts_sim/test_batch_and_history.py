"""An episode's bits do not depend on its batch or on what its evaluator simulated before (both tasks).

What ``bench/context_check.py`` checks over hundreds of generations, on a
smaller scale: a population of tables that push, touch and block (the
all-ones table, its mutants) and random ones is evaluated as one batch; the
same episodes are then evaluated by a second evaluator after a long
unrelated history, shuffled into batches of random sizes, and by a third
one episode at a time. Every episode must come out with the same bits.
Then an evolved population that once broke this (a paper run's generation
339, tests/ebts_sim/data) is evaluated in the batch that changed its bits,
whole and one episode at a time.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from ebts_ga.run.scheduler import by_genome
from ebts_sim.evaluators import make_evaluator

DATA = Path(__file__).parent / 'data'


def population(length: int, rng: np.random.Generator) -> np.ndarray:
    """The all-ones table, 5 of its mutants (a tenth of the bits flipped) and 4 random tables."""
    ones = np.ones(length, np.uint8)
    mutants = [np.where(rng.random(length) < 0.1, 0, 1).astype(np.uint8) for _ in range(5)]
    return np.array([ones, *mutants, *rng.integers(0, 2, (4, length), dtype=np.uint8)])


def bits(outcome) -> tuple:
    """Every number of an episode's outcome by its exact bits (floats as hex)."""
    return tuple(v.hex() if isinstance(v, float) else v for v in dataclasses.astuple(outcome))


@pytest.mark.parametrize('task, agents', [('collective', 4), ('hand', 4)])
def test_each_episode_has_the_same_bits_in_any_batch_after_any_history_and_alone(task, agents):
    rng = np.random.default_rng(33)
    whole, shuffled, alone = (make_evaluator(task, agents) for _ in range(3))
    try:
        genomes = population(whole.spec.genome_length, rng)
        reference = {
            (i, e.episode): bits(e) for i, ev in enumerate(whole.evaluate(genomes).evaluations) for e in ev.episodes
        }
        assert len(set(reference.values())) > len(reference) // 4  # many episodes differ: the check has teeth
        # a long unrelated history: random tables in batches of every size
        for size in (1, 7, 23, 40):
            shuffled.evaluate(rng.integers(0, 2, (size, whole.spec.genome_length), dtype=np.uint8), episodes=[0, 3])
        jobs = list(reference)
        row = whole.episodes_per_evaluation
        rng.shuffle(jobs)
        got: dict[tuple[int, int], tuple] = {}
        while jobs:
            size = int(rng.integers(1, 48))
            part, jobs = jobs[:size], jobs[size:]
            work = by_genome([i * row + e for i, e in part], row)  # as a worker groups its share
            indices = [i for i, _ in work]
            batch = shuffled.evaluate_episodes(genomes[indices], [episodes for _, episodes in work])
            for i, evaluation in zip(indices, batch.evaluations, strict=True):
                got.update({(i, e.episode): bits(e) for e in evaluation.episodes})
        assert got == reference
        for i, e in list(reference)[::3]:  # a third of them alone, one episode per batch
            only = alone.evaluate_episodes(genomes[[i]], [[e]]).evaluations[0].episodes[0]
            assert bits(only) == reference[(i, e)], (i, e)
    finally:
        for evaluator in (whole, shuffled, alone):
            evaluator.close()


def test_an_evolved_population_has_the_same_bits_in_the_batch_that_once_changed_them_and_alone():
    data = json.loads((DATA / 'collective_paper_generation_339.json').read_text())
    genomes = np.array([[int(c) for c in g] for g in data['genomes']], dtype=np.uint8)
    part = data['batch_that_parted']
    parted, whole, alone = (make_evaluator(data['task'], data['agents']) for _ in range(3))
    try:
        in_part = {
            (i, e.episode): bits(e)
            for i, ev in zip(part, parted.evaluate(genomes[part]).evaluations, strict=True)
            for e in ev.episodes
        }
        reference = {
            (i, e.episode): bits(e) for i, ev in enumerate(whole.evaluate(genomes).evaluations) for e in ev.episodes
        }
        assert len(set(in_part.values())) > len(in_part) // 2  # evolved tables whose episodes differ
        assert {key: reference[key] for key in in_part} == in_part
        for i, e in in_part:
            only = alone.evaluate_episodes(genomes[[i]], [[e]]).evaluations[0].episodes[0]
            assert bits(only) == in_part[(i, e)], (i, e)
    finally:
        for evaluator in (parted, whole, alone):
            evaluator.close()
