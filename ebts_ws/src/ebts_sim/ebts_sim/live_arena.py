"""One arena of a task, frame by frame, driven from outside: the physics of a live world (ROS-free).

It wraps the task's evaluator with a single arena, so a live world runs the
very code ``evaluate`` runs: each frame the sensors are read (``sense``), the
agents' commands come back and are applied (``step``), and the goal book
scores the episode. ``table_commands`` gives what the evaluator itself would
command for given actuator bits: a world in lockstep with agents that run
the same table must see exactly those.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ebts_ga.core.tasks import EpisodeOutcome

from .batch_evaluator import BatchEvaluator, GoalBook
from .evaluators import make_evaluator


@dataclass(frozen=True)
class SensedFrame:
    """What the agents' sensors read at the start of a frame."""

    frame: int  # the frame about to be simulated, 1-based
    bits: np.ndarray  # (agents, n) the sensor bits the evaluator's agents would read
    raw: dict[str, np.ndarray]  # the measurements behind them, each (agents, ...) in task units
    state: dict[str, Any]  # poses etc. before the frame (the evaluator's trace snapshot)


class LiveArena:
    """A task's arena of one episode at a time, stepped by the caller."""

    def __init__(self, task: str, agents: int, task_params: Mapping[str, Any] | None = None):
        self.evaluator: BatchEvaluator = make_evaluator(task, agents, task_params)
        self.agents = agents
        self.episode = 0
        self.frame = 0
        self.book: GoalBook | None = None

    @property
    def frames(self) -> int:
        """Frames per episode (execution + evaluation)."""
        return self.evaluator.scoring.frames

    @property
    def episodes(self) -> int:
        """Episodes of the task (goals or initial object positions)."""
        return self.evaluator.episodes_per_evaluation

    def reset(self, episode: int) -> None:
        """Start ``episode`` from its initial state."""
        if not 0 <= episode < self.episodes:
            raise ValueError(f'episode must be 0..{self.episodes - 1}, got {episode}')
        ev = self.evaluator
        ev._start([episode])
        self.episode = episode
        self.frame = 0
        self.book = GoalBook(ev._goal_distance(), ev.scoring, ev.goal_radius)

    def state(self) -> dict[str, Any]:
        """Poses and everything drawn, now."""
        return self.evaluator._snapshot()[0]

    def sense(self) -> SensedFrame:
        """Read every agent's sensors for the next frame."""
        bits = self.evaluator._sense()[0]
        raw = {k: np.asarray(v)[0] for k, v in self.evaluator.raw_readings().items()}
        return SensedFrame(self.frame + 1, bits, raw, self.state())

    def table_commands(self, actuator_bits: np.ndarray) -> np.ndarray:
        """The commands (agents, c) the evaluator would apply for these actuator bits (agents, m)."""
        return self.evaluator.commands(np.asarray(actuator_bits)[None])[0]

    def step(self, commands: np.ndarray) -> None:
        """Apply the agents' commands (agents, c) for one frame."""
        assert self.book is not None, 'reset first'
        self.evaluator.apply(np.asarray(commands, dtype=np.float64)[None])
        self.frame += 1
        self.book.after_frame(self.frame, self.evaluator._goal_distance(), self.evaluator.frame_behaviour())

    @property
    def done(self) -> bool:
        """Whether the episode's last frame has been simulated."""
        return self.frame >= self.frames

    def distance(self) -> float:
        """Object-to-goal distance now [px]."""
        return float(self.evaluator._goal_distance()[0])

    def outcome(self) -> EpisodeOutcome:
        """The episode's score (after its last frame)."""
        assert self.book is not None
        return self.book.outcomes([self.episode])[0]

    def close(self) -> None:
        """Release the physics world."""
        self.evaluator.close()
