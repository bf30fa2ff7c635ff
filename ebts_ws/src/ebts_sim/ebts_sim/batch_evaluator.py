"""The batched evaluation loop shared by the tasks' evaluators.

An evaluation of one genome is ``goal_count`` episodes; a batch of K genomes
is K x episodes *arenas*, all simulated side by side, frame by frame, in one
physics world: per frame, every arena's sensors are read at once (vectorised),
every agent's table row is looked up at once, every actuator command is
applied, and the world steps once. A task supplies the physics (sense, act,
reset, object-to-goal distance); this module owns the frames, the goal
bookkeeping, row usage (the core's row index) and scoring (the core's
episode scoring), so both tasks score the same way.

Determinism: a task must make each arena's physics independent of every other
arena (see each task's world module); the loop itself does nothing that
depends on the batch. Every chunk of a batch starts in a new world holding
its arenas alone: a world carries its history in Bullet's pair cache,
contact manifolds and broadphase tree, and an episode's outcome was seen to
depend on what its world had simulated hundreds of generations before
(docs/performance-log.md, 2026-12-17, "Tried and left"); a world that keeps the slots of a larger
batch also steps them all (a 2-episode hand batch took 4x as long after a
40-arena batch). A new world of 40 arenas (the reset and every body) takes
2.5-3.5 ms for the collective task and 18-24 ms for the hand task.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from ebts_ga.core import TableSpec, validate_genome
from ebts_ga.core.tasks import BEHAVIOURS, Behaviour, EpisodeOutcome, Evaluation, ScoringParams, score_episode, total

if TYPE_CHECKING:  # ebts_sim.render imports this module
    from .render import DrawFrame, View


@dataclass
class EpisodeTrace:
    """Per-frame record of one arena, for pictures (only when asked for)."""

    genome_index: int
    episode: int
    frames: list[dict[str, Any]] = field(default_factory=list)


@dataclass
class BatchResult:
    """Evaluations of a batch, with the rows each genome's agents used."""

    evaluations: list[Evaluation]
    row_usage: np.ndarray  # (K, 2^n) frames x agents per row
    traces: list[EpisodeTrace]  # empty unless record=True
    episode_usage: list[np.ndarray]  # per genome (its episodes, 2^n): the row usage of each episode, in order


class GoalBook:
    """The goal bookkeeping of running episodes, frame by frame: what their scores need.

    The evaluator and a live world keep it the same way: the frame at which
    each arena's object last entered the goal area, whether it is inside,
    the distances at the end of the execution and evaluation frames, and the
    behaviour counts (``Behaviour``) so far.
    """

    def __init__(self, distance: np.ndarray, scoring: ScoringParams, goal_radius: float):
        self.scoring = scoring
        self.goal_radius = goal_radius
        self.distance = distance
        self.execution_distance = distance
        self.inside = np.zeros(len(distance), dtype=bool)
        self.entered = np.zeros(len(distance), dtype=np.int64)
        self.behaviour = np.zeros((len(distance), len(BEHAVIOURS)), dtype=np.int64)

    def after_frame(self, frame: int, distance: np.ndarray, behaviour: np.ndarray) -> None:
        """Record the object-to-goal distances (A,) [px] and behaviour counts (A, 3) of frame ``frame`` (1-based)."""
        self.behaviour += behaviour
        self.distance = distance
        now_inside = distance <= self.goal_radius
        np.copyto(self.entered, frame, where=now_inside > self.inside)  # entered now: inside, and was not
        self.inside = now_inside
        if frame == self.scoring.execution_frames:
            self.execution_distance = distance

    def outcomes(self, episodes: Sequence[int]) -> list[EpisodeOutcome]:
        """The score of each arena's episode (call after its last frame)."""
        out = []
        for a, e in enumerate(episodes):
            delivery = int(self.entered[a]) if self.inside[a] else None
            counts = Behaviour(*(int(n) for n in self.behaviour[a]))
            out.append(
                score_episode(
                    e, float(self.execution_distance[a]), float(self.distance[a]), delivery, self.scoring, counts
                )
            )
        return out


class BatchEvaluator(ABC):
    """Evaluates genomes on a task whose episodes run as arenas of one physics world."""

    spec: TableSpec
    scoring: ScoringParams
    goal_radius: float
    episodes_per_evaluation: int
    agents: int
    max_arenas: int = 160

    # -- what a task implements -----------------------------------------------------
    @abstractmethod
    def _begin(self, episodes: Sequence[int]) -> None:
        """Lay out arenas 0..len(episodes)-1 for these episodes, at their start state."""

    @abstractmethod
    def _new_world(self) -> None:
        """Close this evaluator's physics world and make a new, empty one (``_begin`` builds its arenas)."""

    @abstractmethod
    def _build(self, arenas: int) -> None:
        """Build this many arena slots in the new, empty world, before any episode is known (``_begin`` sets them)."""

    @abstractmethod
    def _sense(self) -> np.ndarray:
        """Sensor bits of every agent of every active arena, (A, agents, n) uint8."""

    @abstractmethod
    def commands(self, actuators: np.ndarray) -> np.ndarray:
        """What actuator bits (A, agents, m) make the actuators do: (A, agents, c) task units.

        Collective: (left, right) wheel speeds [px/frame]; hand: the two joint
        rates [rad/s]. A live world applies the same commands from its agents.
        """

    @abstractmethod
    def apply(self, commands: np.ndarray) -> None:
        """Apply commands (A, agents, c) and advance the world one frame."""

    def _act(self, actuators: np.ndarray) -> None:
        """Apply actuator bits (A, agents, m) and advance the world one frame."""
        self.apply(self.commands(actuators))

    def row_commands(self, tables: np.ndarray) -> np.ndarray | None:
        """Commands of every row of these tables (T, rows, c), where they depend on the actuator bits alone.

        None (the default) where they depend on the state too; then each frame's
        actuator bits go through :meth:`commands`.
        """
        return None

    def _row_actions(self, tables: np.ndarray) -> np.ndarray | None:
        """What the loop looks up per row and frame (T, rows, ...), for :meth:`_act_rows`; default: row commands."""
        return self.row_commands(tables)

    def _act_rows(self, actions: np.ndarray) -> None:
        """Apply the looked-up actions (A, agents, ...) of :meth:`_row_actions` and advance one frame."""
        self.apply(actions)

    @abstractmethod
    def _goal_distance(self) -> np.ndarray:
        """Object-to-goal distance of every active arena, (A,) [px]."""

    @abstractmethod
    def frame_behaviour(self) -> np.ndarray:
        """Each active arena's behaviour counts (A, 3) of the frame just simulated, in ``BEHAVIOURS`` order."""

    @abstractmethod
    def picture(self) -> tuple[DrawFrame, View]:
        """(draw function, View) to render this task's traces with ebts_sim.render."""

    @abstractmethod
    def close(self) -> None:
        """Release the physics world."""

    def _snapshot(self) -> list[dict[str, Any]]:
        """Per-arena state for traces (tasks override to add what they draw)."""
        return [{} for _ in range(self._active)]

    @abstractmethod
    def raw_readings(self) -> dict[str, np.ndarray]:
        """What the sensors measured at the last ``_sense``, by name, each (A, agents, ...) in task units."""

    # -- the loop ---------------------------------------------------------------------
    _active = 0
    _world_used = False  # whether the world has simulated anything since it was made
    _prepared = 0  # arena slots that prepare built in the unused world (0: none)

    def prepare(self, arenas: int) -> None:
        """Build the world of a next batch of ``arenas`` arenas now, while there is nothing to do.

        A worker calls it after answering, with its last batch's size: the
        next batch of that size (its first chunk) then starts without making a
        world and building its bodies (collective, 40 arenas: 2.5 ms; hand:
        19 ms). A batch of another size makes its own world, as without it.
        It changes no result: the world gets the same calls in the same order,
        only earlier.
        """
        arenas = min(arenas, self.max_arenas)
        if arenas < 1 or (not self._world_used and self._prepared == arenas):
            return
        self._world_used, self._prepared = True, 0  # should this fail, _start makes a new world
        self._new_world()
        self._build(arenas)
        self._world_used, self._prepared = False, arenas

    def _start(self, episodes: Sequence[int]) -> None:
        """Lay out arenas for these episodes in a world that has simulated nothing yet (see the module docstring)."""
        if self._world_used or self._prepared not in (0, len(episodes)):
            self._new_world()
        self._world_used, self._prepared = True, 0
        self._active = len(episodes)
        self._begin(episodes)

    def evaluate(
        self,
        genomes: np.ndarray | Sequence[np.ndarray | Sequence[int]],
        episodes: Sequence[int] | None = None,
        record: bool = False,
    ) -> BatchResult:
        """Evaluate each genome on ``episodes`` (default: all of them).

        Raises ValueError for a genome of the wrong length or with values other
        than 0/1, before anything is simulated.
        """
        episodes = list(range(self.episodes_per_evaluation) if episodes is None else episodes)
        return self.evaluate_episodes(genomes, [episodes] * len(genomes), record)

    def evaluate_episodes(
        self,
        genomes: np.ndarray | Sequence[np.ndarray | Sequence[int]],
        episodes: Sequence[Sequence[int]],
        record: bool = False,
        between_frames: Callable[[], None] | None = None,
    ) -> BatchResult:
        """Evaluate genome i on ``episodes[i]`` only (ascending): what skipping leaves to simulate.

        An evaluation's fitness is then the sum over those episodes. Raises
        ValueError for a bad genome or episode, before anything is simulated.
        ``between_frames`` is called after every frame: a worker keeps its node
        alive with it (heartbeats) while a long batch runs. It must not touch
        this evaluator.
        """
        checked = [validate_genome(g, self.spec.genome_length) for g in genomes]
        if len(episodes) != len(checked):
            raise ValueError(f'{len(episodes)} episode lists for {len(checked)} genomes')
        for listed in episodes:
            for e in listed:
                if not 0 <= int(e) < self.episodes_per_evaluation:
                    raise ValueError(f'episode {e} is outside 0..{self.episodes_per_evaluation - 1}')
        tables = np.array([g.reshape(self.spec.rows, self.spec.m) for g in checked], dtype=np.uint8).reshape(
            -1, self.spec.rows, self.spec.m
        )
        jobs = [(g, int(e)) for g, listed in enumerate(episodes) for e in listed]
        outcomes: list[list[EpisodeOutcome]] = [[] for _ in checked]
        job_usage = np.zeros((len(jobs), self.spec.rows), dtype=np.int64)
        traces: list[EpisodeTrace] = []
        for start in range(0, len(jobs), self.max_arenas):
            chunk = jobs[start : start + self.max_arenas]
            job_usage[start : start + len(chunk)] = self._run_chunk(
                chunk, tables, outcomes, traces if record else None, between_frames
            )
        job_genome = np.array([g for g, _ in jobs], dtype=np.int64)
        usage = np.zeros((len(checked), self.spec.rows), dtype=np.int64)
        np.add.at(usage, job_genome, job_usage)
        per_genome = [job_usage[job_genome == g] for g in range(len(checked))]
        return BatchResult([total(o) for o in outcomes], usage, traces, per_genome)

    def _run_chunk(
        self,
        chunk: list[tuple[int, int]],
        tables: np.ndarray,
        outcomes: list[list[EpisodeOutcome]],
        traces: list[EpisodeTrace] | None,
        between_frames: Callable[[], None] | None = None,
    ) -> np.ndarray:
        """Simulate one chunk of (genome, episode) jobs side by side; returns each one's row usage (A, rows)."""
        arena_genome = np.array([g for g, _ in chunk])
        a, n_rows = len(chunk), self.spec.rows
        self._start([e for _, e in chunk])
        # Per frame: row = sensor bits as a binary number; the arena's row r is entry arena * rows + r of
        # the flattened tables. Rows are counted once, after the last frame.
        weights = (1 << np.arange(self.spec.n - 1, -1, -1)).astype(np.int64)
        first_row = (np.arange(a) * n_rows)[:, None]
        row_actions = self._row_actions(tables)
        if row_actions is not None:
            lookup = row_actions[arena_genome].reshape(a * n_rows, *row_actions.shape[2:])
        else:
            lookup = tables[arena_genome].reshape(a * n_rows, self.spec.m)
        visited = np.empty((self.scoring.frames, a, self.agents), dtype=np.int64)
        if traces is not None:
            run_traces = [EpisodeTrace(int(g), e) for g, e in chunk]
            for t, snap in zip(run_traces, self._snapshot(), strict=True):
                t.frames.append(snap)
        book = GoalBook(self._goal_distance(), self.scoring, self.goal_radius)
        for frame in range(1, self.scoring.frames + 1):
            flat = np.matmul(self._sense(), weights, out=visited[frame - 1])
            flat += first_row
            if row_actions is None:
                self._act(lookup[flat])
            else:
                self._act_rows(lookup[flat])
            book.after_frame(frame, self._goal_distance(), self.frame_behaviour())
            if traces is not None:
                for t, snap in zip(run_traces, self._snapshot(), strict=True):
                    t.frames.append(snap)
            if between_frames is not None:
                between_frames()
        visits = np.bincount(visited.ravel(), minlength=a * n_rows).reshape(a, n_rows)
        for (g, _), outcome in zip(chunk, book.outcomes([e for _, e in chunk]), strict=True):
            outcomes[g].append(outcome)
        if traces is not None:
            traces.extend(run_traces)
        return visits
