"""Episode fitness shared by both tasks (paper eqs. 7 and 8, with the accident guard).

Per episode:

* ``E1 = K1 / max(d, d_min)`` where ``d`` is the larger of the object-to-goal
  distance at the end of the execution frames and at the end of the
  evaluation frames (so an object that was near the goal only by accident, or
  that drifted away, does not score high); with K1 = 1,000 and d_min = 10 px,
  E1 <= 100, the paper's "one hundred points for one goal".
* ``E2 = K2 / t`` where ``t`` is the frame (1-based) at which the object last
  entered the goal area, counted only if it is still inside at the end of the
  evaluation frames; otherwise 0.

Fitness = sum over episodes of E1 + E2.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

from .params import TaskParams


@dataclass(frozen=True, kw_only=True)
class ScoringParams(TaskParams):
    """Constants of the fitness (defaults: docs/design.md's reading of the paper)."""

    k1: float = 1000.0  # paper: "K1 is assumed to be 1,000" (digits lost: 1, -> 1,000)
    d_min: float = 10.0  # ours: caps E1 at 100 points per goal, as the paper states
    k2: float = 2000.0  # ours: the text's "K = 2 6 and 16" is unreadable
    execution_frames: int = 180  # paper: 180 frames of task execution per goal
    evaluation_frames: int = 90  # paper: 90 frames of task evaluation per goal

    def __post_init__(self) -> None:
        if self.execution_frames < 1 or self.evaluation_frames < 0:
            raise ValueError('execution_frames must be >= 1 and evaluation_frames >= 0')
        if not self.d_min > 0:
            raise ValueError('d_min must be > 0')

    @property
    def frames(self) -> int:
        """Frames per episode."""
        return self.execution_frames + self.evaluation_frames


BEHAVIOURS = ('robot_contact_frames', 'obstruction_frames', 'grasp_frames')


@dataclass(frozen=True)
class Behaviour:
    """What the agents did in an episode that the paper describes, counted over its frames (not scored).

    Collective: ``robot_contact_frames``, frames ending with two robots
    touching; ``obstruction_frames``, robot-frames in which another robot was
    in the way of a robot's move (under ``robot_contact`` block it stopped
    the move; under shove the robot shoved it). Hand: ``grasp_frames``,
    frames in which two or more fingertips touch the object from opposite
    sides (contact normals more than 90 degrees apart). The other task's
    counts are 0.
    """

    robot_contact_frames: int = 0
    obstruction_frames: int = 0
    grasp_frames: int = 0


@dataclass(frozen=True)
class EpisodeOutcome:
    """What one episode scored."""

    episode: int
    e1: float
    e2: float
    delivery_frame: int | None  # frame of the counted goal entry, None if not delivered
    final_distance: float  # object-to-goal distance at the end of evaluation [px]
    execution_distance: float  # ... and at the end of execution [px]
    behaviour: Behaviour = Behaviour()

    @property
    def fitness(self) -> float:
        """E1 + E2."""
        return self.e1 + self.e2


@dataclass(frozen=True)
class Evaluation:
    """The evaluation of one genome: its episodes and their sum."""

    fitness: float
    episodes: tuple[EpisodeOutcome, ...]


def score_episode(
    episode: int,
    execution_distance: float,
    final_distance: float,
    delivery_frame: int | None,
    params: ScoringParams,
    behaviour: Behaviour = Behaviour(),
) -> EpisodeOutcome:
    """Score one episode from its two distances and the frame the object last entered the goal."""
    d = max(execution_distance, final_distance)
    e1 = params.k1 / max(d, params.d_min)
    e2 = params.k2 / delivery_frame if delivery_frame else 0.0
    return EpisodeOutcome(episode, e1, e2, delivery_frame, final_distance, execution_distance, behaviour)


def fitness_sum(episodes: Iterable[Any]) -> float:
    """A fitness: E1 + E2 of each episode (anything with ``e1`` and ``e2``), summed in the order given.

    The one place where a fitness is added up: the evaluator's, a worker's
    answer and the coordinator's check of it must agree to the last bit.
    """
    return sum(float(e.e1) + float(e.e2) for e in episodes)


def total(episodes: Sequence[EpisodeOutcome]) -> Evaluation:
    """Sum episodes (in episode order) into an Evaluation."""
    ordered = tuple(sorted(episodes, key=lambda e: e.episode))
    return Evaluation(fitness_sum(ordered), ordered)
