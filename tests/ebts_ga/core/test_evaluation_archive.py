"""The skipping archive: a genome matches an archived one exactly when it agrees on every row that one used."""

from __future__ import annotations

import numpy as np
import pytest

from ebts_ga.core.evaluation_archive import EpisodeArchives, EvaluationArchive, plan_everything

ROWS, M = 8, 2


def genome(rows: list[list[int]]) -> np.ndarray:
    return np.array(rows, np.uint8).reshape(-1)


BASE = genome([[0, 1], [1, 1], [0, 0], [1, 0], [0, 1], [1, 1], [0, 0], [1, 0]])
USAGE = np.array([5, 0, 3, 0, 0, 0, 1, 0])  # rows 0, 2 and 6 were used


def test_a_genome_matches_when_it_differs_only_on_rows_the_evaluation_never_used():
    archive = EvaluationArchive(ROWS, M)
    assert archive.match(BASE) is None  # empty
    archive.add(BASE, USAGE, 3, 7, 'result')
    other = BASE.reshape(ROWS, M).copy()
    other[[1, 3, 4, 5, 7]] ^= 1  # every unused row changed
    hit = archive.match(other.reshape(-1))
    assert hit is not None and (hit.generation, hit.index, hit.payload) == (3, 7, 'result')
    for row in (0, 2, 6):  # one bit of one used row changed: no match
        changed = BASE.reshape(ROWS, M).copy()
        changed[row, 1] ^= 1
        assert archive.match(changed.reshape(-1)) is None


def test_the_oldest_match_wins_and_the_oldest_entry_is_forgotten_first():
    archive = EvaluationArchive(ROWS, M, capacity=3)
    for k in range(3):
        archive.add(BASE, USAGE, k, 0, k)
    assert archive.match(BASE).payload == 0
    archive.add(1 - BASE, USAGE, 3, 0, 3)  # overwrites entry 0
    assert archive.match(BASE).payload == 1
    assert archive.match(1 - BASE).payload == 3
    assert archive.size == 3


@pytest.mark.parametrize('seed', range(20))
def test_matching_agrees_with_a_plain_loop(seed):
    rng = np.random.default_rng(seed)
    archive = EvaluationArchive(ROWS, M, capacity=5)
    entries = []
    for k in range(7):
        g = rng.integers(0, 2, ROWS * M, dtype=np.uint8)
        u = rng.integers(0, 2, ROWS) * rng.integers(1, 4, ROWS)
        archive.add(g, u, k, 0, k)
        entries = (entries + [(g, u, k)])[-5:]
    child = entries[2][0].copy()
    flips = rng.integers(0, 2, ROWS * M, dtype=np.uint8) * rng.integers(0, 2, ROWS * M, dtype=np.uint8)
    child ^= flips
    expected = next(
        (
            k
            for g, u, k in entries
            if all((g.reshape(ROWS, M)[r] == child.reshape(ROWS, M)[r]).all() for r in np.flatnonzero(u))
        ),
        None,
    )
    hit = archive.match(child)
    assert (hit.payload if hit else None) == expected


def test_episodes_are_matched_one_by_one_and_a_genome_is_simulated_on_the_others_only():
    archives = EpisodeArchives(3, ROWS, M)
    assert archives.plan(BASE[None], [0]) == plan_everything([0], 3)  # nothing archived: everything simulated
    archives.add(BASE, 0, [1, 0, 0, 0, 0, 0, 0, 0], 4, 2, 'episode 0')  # episode 0 used row 0
    archives.add(BASE, 1, [0, 0, 2, 0, 0, 0, 0, 0], 4, 2, 'episode 1')  # episode 1 used row 2
    child = BASE.reshape(ROWS, M).copy()
    child[2] ^= 1  # a row only episode 1 used
    plan = archives.plan(np.stack([BASE, child.reshape(-1)]), [0, 1])
    assert plan.simulate == {0: [2], 1: [1, 2]}  # episode 2 was never simulated
    assert {i: {e: m.payload for e, m in r.items()} for i, r in plan.reused.items()} == {
        0: {0: 'episode 0', 1: 'episode 1'},
        1: {0: 'episode 0'},
    }
    assert not plan.complete_without_simulation(1)
    archives.add(BASE, 2, [0] * ROWS, 4, 2, 'episode 2')  # an episode that used no row at all: anything matches
    assert archives.plan(child.reshape(1, -1), [0]).simulate == {0: [1]}
