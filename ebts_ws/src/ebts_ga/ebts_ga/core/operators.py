"""Genetic operators of the simple GA: small pure functions over numpy arrays.

Genomes are uint8 arrays of 0/1, one row per individual. Every random draw
comes from the ``numpy.random.Generator`` passed in; nothing touches global
randomness. Operators return new arrays and never change their inputs.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

Genomes = npt.NDArray[np.uint8]
Mask = npt.NDArray[np.bool_]
Indices = npt.NDArray[np.intp]


def usable_fitness(fitness: npt.ArrayLike) -> Mask:
    """Boolean mask of fitness values the GA can use: finite and >= 0.

    NaN, +-inf and negative values (a failed or broken evaluation) are
    unusable: they rank below every usable value, are never elite and get no
    share of the roulette wheel.
    """
    f = np.asarray(fitness, dtype=np.float64)
    return np.isfinite(f) & (f >= 0)


def ranking_key(fitness: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """Fitness with unusable values replaced by -inf, for sorting best first."""
    f = np.asarray(fitness, dtype=np.float64)
    return np.where(usable_fitness(f), f, -np.inf)


def rank_best_first(fitness: npt.ArrayLike) -> Indices:
    """Indices sorting ``fitness`` best first; ties keep their original order."""
    return np.argsort(-ranking_key(fitness), kind='stable')


def roulette_select(fitness: npt.ArrayLike, count: int, rng: np.random.Generator) -> Indices:
    """Indices of ``count`` parents drawn with p_i = g_i / sum_k g_k (paper eq. 1).

    Unusable fitness weighs 0. When no individual has positive usable fitness
    (all zero, e.g. a first generation that never moved the object), the wheel
    is flat over the usable individuals, or over everyone if none is usable.
    """
    f = np.asarray(fitness, dtype=np.float64)
    ok = usable_fitness(f)
    weights = np.where(ok, f, 0.0)
    total = weights.sum()
    if not total > 0:
        weights = ok.astype(np.float64) if ok.any() else np.ones_like(weights)
        total = weights.sum()
    cumulative = np.cumsum(weights)
    spins = rng.random(count) * total
    picks: Indices = np.minimum(np.searchsorted(cumulative, spins, side='right'), len(f) - 1)
    return picks


def uniform_crossover(
    a: Genomes, b: Genomes, rng: np.random.Generator, swap_probability: float = 0.5
) -> tuple[Genomes, Genomes]:
    """Swap each locus of each pair (rows of ``a`` and ``b``) with ``swap_probability``."""
    mask = rng.random(a.shape) < swap_probability
    return np.where(mask, b, a), np.where(mask, a, b)


def one_point_crossover(a: Genomes, b: Genomes, rng: np.random.Generator) -> tuple[Genomes, Genomes]:
    """Swap everything from one random cut point (1..G-1) on, per pair."""
    return multi_point_crossover(a, b, rng, points=1)


def multi_point_crossover(a: Genomes, b: Genomes, rng: np.random.Generator, points: int = 2) -> tuple[Genomes, Genomes]:
    """Cut each pair at ``points`` distinct random loci; swap every other segment."""
    pairs, length = a.shape
    if not 1 <= points < length:
        raise ValueError(f'points must be 1..{length - 1}, got {points}')
    # distinct cut positions in 1..G-1 per pair: sort random keys, keep the first k
    cuts = np.argsort(rng.random((pairs, length - 1)), axis=1)[:, :points] + 1
    loci = np.arange(length)
    crossed = (loci[None, :, None] >= cuts[:, None, :]).sum(axis=2) % 2 == 1
    return np.where(crossed, b, a), np.where(crossed, a, b)


def bit_flip_mutation(genomes: Genomes, rate: float, rng: np.random.Generator) -> Genomes:
    """Flip each bit independently with probability ``rate``."""
    flips = rng.random(genomes.shape) < rate
    flipped: Genomes = genomes ^ flips.astype(genomes.dtype)
    return flipped


CROSSOVERS = ('uniform', 'one_point', 'multi_point')


def crossover(
    a: Genomes, b: Genomes, kind: str, rate: float, rng: np.random.Generator, points: int = 2
) -> tuple[Genomes, Genomes]:
    """Cross each pair with probability ``rate`` by ``kind``; other pairs are copied."""
    if kind == 'uniform':
        c, d = uniform_crossover(a, b, rng)
    elif kind == 'one_point':
        c, d = one_point_crossover(a, b, rng)
    elif kind == 'multi_point':
        c, d = multi_point_crossover(a, b, rng, points)
    else:
        raise ValueError(f'unknown crossover {kind!r}; choose from {CROSSOVERS}')
    crossed = (rng.random(len(a)) < rate)[:, None]
    return np.where(crossed, c, a), np.where(crossed, d, b)
