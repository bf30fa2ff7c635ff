"""Goldberg's simple GA as the paper runs it, with an ask/tell interface.

One generation (paper section IV.c, steps 3-8):

1. the elites are the best ``elites`` individuals of the current population;
2. ``population`` parents are drawn by roulette wheel (eq. 1) from it;
3. consecutive parents are paired and crossed with probability ``crossover_rate``
   (uniform crossover by default, one-point and multi-point also available);
4. every child bit flips with probability ``mutation_rate``;
5. the ``population`` children are evaluated (``ask`` hands them out, ``tell``
   or ``report`` brings their fitness back); elites are not re-evaluated;
6. the next population is the best ``population`` of elites + children, in
   descending fitness (ties: elites first, then children in order).

Generation 0 is the random initial population. A run of ``g`` generations
therefore spends ``population * g`` evaluations: the paper's 10 x 2,000 =
20,000 trials.

Unusable fitness (NaN, +-inf, negative) is recorded as reported but ranks
below every usable value, is never elite and never wins the roulette wheel;
see :mod:`ebts_ga.core.operators`.

Reproducibility: all randomness comes from one PCG64 generator seeded by
``seed`` and is drawn only in ``ask``, so the order in which fitness values
arrive cannot change anything. ``to_dict``/``from_dict`` capture the whole
state (population, fitness, generation, RNG state, the batch in flight) as
plain JSON-able data: a restored GA continues exactly as the original would.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from .genome import genomes_from_strings, genomes_to_strings
from .operators import CROSSOVERS, bit_flip_mutation, crossover, rank_best_first, roulette_select, usable_fitness
from .search_space import SearchSpace

STATE_VERSION = 1

Genomes = npt.NDArray[np.uint8]
Floats = npt.NDArray[np.float64]


@dataclass(frozen=True, kw_only=True)
class GAConfig:
    """Parameters of a simple GA run (paper defaults: N = 10, 2 elites, uniform crossover)."""

    genome_length: int
    population: int = 10
    elites: int = 2
    crossover: str = 'uniform'
    crossover_rate: float = 1.0
    crossover_points: int = 2
    mutation_rate: float = 0.01
    seed: int = 0

    def __post_init__(self) -> None:
        problems = []
        if self.genome_length < 2:
            problems.append(f'genome_length must be >= 2, got {self.genome_length}')
        if self.population < 2:
            problems.append(f'population must be >= 2, got {self.population}')
        if not 0 <= self.elites <= self.population:
            problems.append(f'elites must be 0..population ({self.population}), got {self.elites}')
        if self.crossover not in CROSSOVERS:
            problems.append(f'crossover must be one of {CROSSOVERS}, got {self.crossover!r}')
        if self.crossover == 'multi_point' and not 1 <= self.crossover_points < self.genome_length:
            problems.append(f'crossover_points must be 1..{self.genome_length - 1}')
        for name in ('crossover_rate', 'mutation_rate'):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and 0.0 <= value <= 1.0):
                problems.append(f'{name} must be in [0, 1], got {value!r}')
        if not isinstance(self.seed, int) or self.seed < 0:
            problems.append(f'seed must be a non-negative integer, got {self.seed!r}')
        if problems:
            raise ValueError('; '.join(problems))

    def to_dict(self) -> dict[str, Any]:
        """Plain-data form."""
        return asdict(self)


@dataclass(frozen=True)
class GenerationRecord:
    """Statistics of one completed generation (over usable fitness values)."""

    generation: int
    best: float
    mean: float
    worst: float
    std: float
    evaluations: int
    unusable: int

    def to_dict(self) -> dict[str, Any]:
        """Plain-data form."""
        return asdict(self)


def _float_out(x: float) -> float | str:
    return float(x) if math.isfinite(x) else repr(float(x))


def _float_in(x: float | str) -> float:
    return float(x)


@dataclass
class _Batch:
    """The genomes handed out by ``ask`` and the fitness reported for them so far."""

    genomes: Genomes
    fitness: Floats
    known: npt.NDArray[np.bool_]


class SimpleGA:
    """The simple GA with explicit state; see the module docstring for the procedure."""

    def __init__(self, config: GAConfig):
        self.config = config
        self.rng = np.random.Generator(np.random.PCG64(config.seed))
        self.generation = -1  # last completed generation (-1: none yet)
        self.population: Genomes | None = None  # (N, G), best first
        self.fitness: Floats | None = None  # (N,), as reported
        self.evaluations = 0
        self.history: list[GenerationRecord] = []
        self._batch: _Batch | None = None

    # -- ask / tell ------------------------------------------------------------
    def ask(self) -> Genomes:
        """The genomes of the next generation to evaluate, (N, G) uint8.

        Asking again before the batch is complete returns the same batch.
        """
        if self._batch is None:
            cfg = self.config
            if self.population is None:
                batch = self.rng.integers(0, 2, (cfg.population, cfg.genome_length), dtype=np.uint8)
            else:
                batch = self._breed()
            self._batch = _Batch(batch, np.full(len(batch), np.nan), np.zeros(len(batch), dtype=bool))
        return self._batch.genomes.copy()

    @property
    def missing(self) -> npt.NDArray[np.intp]:
        """Indices of the asked genomes whose fitness has not been reported."""
        if self._batch is None:
            return np.zeros(0, dtype=np.intp)
        return np.flatnonzero(~self._batch.known)

    def _asked(self) -> _Batch:
        if self._batch is None:
            raise RuntimeError('nothing was asked')
        return self._batch

    def report(self, index: int, fitness: float) -> GenerationRecord | None:
        """Fitness of asked genome ``index``; completes the generation when it is the last.

        A second report for the same index is ignored (the first one counts).
        """
        batch = self._asked()
        if not 0 <= index < len(batch.genomes):
            raise IndexError(f'index {index} is outside the batch of {len(batch.genomes)}')
        if not batch.known[index]:
            batch.fitness[index] = float(fitness)
            batch.known[index] = True
        if batch.known.all():
            return self._complete()
        return None

    def tell(self, fitness: npt.ArrayLike) -> GenerationRecord:
        """Fitness of the whole asked batch, in ``ask`` order; completes the generation."""
        values = np.asarray(fitness, dtype=np.float64)
        batch = self._asked()
        if values.shape != (len(batch.genomes),):
            raise ValueError(f'expected {len(batch.genomes)} fitness values, got shape {values.shape}')
        batch.fitness = values.copy()
        batch.known[:] = True
        return self._complete()

    # -- internals -------------------------------------------------------------
    def _current(self) -> tuple[Genomes, Floats]:
        if self.population is None or self.fitness is None:
            raise RuntimeError('no generation has been completed')
        return self.population, self.fitness

    def _breed(self) -> Genomes:
        cfg = self.config
        population, fitness = self._current()
        pairs = (cfg.population + 1) // 2
        parents = roulette_select(fitness, 2 * pairs, self.rng)
        a, b = population[parents[0::2]], population[parents[1::2]]
        c, d = crossover(a, b, cfg.crossover, cfg.crossover_rate, self.rng, cfg.crossover_points)
        children = np.stack([c, d], axis=1).reshape(2 * pairs, cfg.genome_length)[: cfg.population]
        return bit_flip_mutation(children, cfg.mutation_rate, self.rng)

    def _complete(self) -> GenerationRecord:
        cfg = self.config
        batch = self._asked()
        children, child_fitness = batch.genomes, batch.fitness
        self.evaluations += len(children)
        if self.population is None or self.fitness is None:
            pool, pool_fitness = children, child_fitness
        else:
            elite = [i for i in range(cfg.population) if usable_fitness(self.fitness[i])][: cfg.elites]
            pool = np.concatenate([self.population[elite], children])
            pool_fitness = np.concatenate([self.fitness[elite], child_fitness])
        order = rank_best_first(pool_fitness)[: cfg.population]
        self.population, self.fitness = pool[order], pool_fitness[order]
        self.generation += 1
        self._batch = None
        record = self._record()
        self.history.append(record)
        return record

    def _record(self) -> GenerationRecord:
        _, fitness = self._current()
        ok = usable_fitness(fitness)
        f = fitness[ok]
        if f.size:
            stats = (float(f.max()), float(f.mean()), float(f.min()), float(f.std()))
        else:
            stats = (math.nan,) * 4
        return GenerationRecord(self.generation, *stats, self.evaluations, int((~ok).sum()))

    # -- results ---------------------------------------------------------------
    def best(self) -> tuple[Genomes, float]:
        """The best genome found so far and its fitness."""
        population, fitness = self._current()
        return population[0].copy(), float(fitness[0])

    def search_space(self) -> SearchSpace:
        """2^G possible tables versus the evaluations (trials) spent so far."""
        return SearchSpace(self.config.genome_length, self.evaluations)

    # -- state -----------------------------------------------------------------
    def to_dict(self, include_history: bool = True) -> dict[str, Any]:
        """The whole state as plain JSON-able data.

        ``include_history=False`` leaves out the history, which a caller that
        stores it elsewhere, one generation at a time, passes back to ``from_dict``.
        """
        pending = None
        if self._batch is not None:
            pending = {
                'genomes': genomes_to_strings(self._batch.genomes),
                'fitness': [_float_out(x) for x in self._batch.fitness],
                'known': [bool(k) for k in self._batch.known],
            }
        return {
            'state_version': STATE_VERSION,
            'config': self.config.to_dict(),
            'generation': self.generation,
            'evaluations': self.evaluations,
            'population': None if self.population is None else genomes_to_strings(self.population),
            'fitness': None if self.fitness is None else [_float_out(x) for x in self.fitness],
            'rng': self.rng.bit_generator.state,
            'pending': pending,
            'history': [r.to_dict() for r in self.history] if include_history else None,
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any], history: list[GenerationRecord] | None = None) -> 'SimpleGA':
        """Restore a GA saved by ``to_dict`` (``history`` when it was saved without)."""
        if data.get('state_version') != STATE_VERSION:
            raise ValueError(f'unsupported GA state version {data.get("state_version")!r}')
        ga = cls(GAConfig(**data['config']))
        ga.generation = int(data['generation'])
        ga.evaluations = int(data['evaluations'])
        if data['population'] is not None:
            ga.population = genomes_from_strings(data['population'])
            ga.fitness = np.array([_float_in(x) for x in data['fitness']])
        ga.rng.bit_generator.state = data['rng']
        if data['pending'] is not None:
            ga._batch = _Batch(
                genomes_from_strings(data['pending']['genomes']),
                np.array([_float_in(x) for x in data['pending']['fitness']]),
                np.array(data['pending']['known'], dtype=bool),
            )
        if data['history'] is not None:
            ga.history = [GenerationRecord(**r) for r in data['history']]
        else:
            latest = {r.generation: r for r in (history or []) if r.generation <= ga.generation}
            ga.history = [latest[g] for g in sorted(latest)]
            if [r.generation for r in ga.history] != list(range(ga.generation + 1)):
                raise ValueError(f'history must hold generations 0..{ga.generation}')
        return ga


def evolve(
    fitness_fn: Callable[[Genomes], npt.ArrayLike],
    config: GAConfig,
    generations: int,
    on_generation: Callable[[SimpleGA, GenerationRecord], None] | None = None,
) -> SimpleGA:
    """Run ``generations`` generations in-process (generation 0 included).

    ``fitness_fn`` maps a (k, G) batch of genomes to k fitness values.
    ``on_generation`` is called after each generation (progress, logging).
    """
    if generations < 1:
        raise ValueError(f'generations must be >= 1, got {generations}')
    return advance(SimpleGA(config), fitness_fn, generations, on_generation)


def advance(
    ga: SimpleGA,
    fitness_fn: Callable[[Genomes], npt.ArrayLike],
    generations: int,
    on_generation: Callable[[SimpleGA, GenerationRecord], None] | None = None,
) -> SimpleGA:
    """Carry ``ga`` on in-process until it has ``generations`` generations; one that far already is left as it is.

    A run carried on from generation g computes what one run of ``generations``
    computes (nothing in the GA depends on where a run will stop), so a
    shorter history is a prefix of a longer one of the same seed.
    """
    while ga.generation + 1 < generations:
        batch = ga.ask()
        record = ga.tell(np.asarray(fitness_fn(batch), dtype=np.float64))
        if on_generation is not None:
            on_generation(ga, record)
    return ga
