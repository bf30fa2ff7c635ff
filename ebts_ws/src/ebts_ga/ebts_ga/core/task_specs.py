"""The table layouts of the paper's two tasks (physics lives in ebts_sim).

Collective transport (n = 5, m = 4, G = 128): IR S1 front, S2 at +45 deg
(left), S3 at -45 deg (right), photo S4 left, S5 right; each wheel a 2-bit
speed 00 stop, 01 slow, 10 medium, 11 fast.

Multi-fingered hand (n = 6, m = 4, G = 256): three tactile elements (at +45,
0 and -45 deg about the fingertip's outward direction), each a 2-bit grade of
its normal force; A1 move/stop and A2..A4 one of 8 directions, 000 = +x and
then counter-clockwise in 45 deg steps (our reading of the paper's Table 2).
"""
from __future__ import annotations

from dataclasses import dataclass

from .spec import BitField, BitLayout, TableSpec

WHEEL_SPEEDS = ('stop', 'slow', 'medium', 'fast')
FORCE_GRADES = ('none', 'light', 'medium', 'strong')
DIRECTIONS = ('E', 'NE', 'N', 'NW', 'W', 'SW', 'S', 'SE')

COLLECTIVE = TableSpec(
    'collective',
    BitLayout.of('ir_front', 'ir_left', 'ir_right', 'photo_left', 'photo_right'),
    BitLayout.of(BitField('left_wheel', 2, WHEEL_SPEEDS), BitField('right_wheel', 2, WHEEL_SPEEDS)),
)

HAND = TableSpec(
    'hand',
    BitLayout.of(BitField('touch_left', 2, FORCE_GRADES), BitField('touch_center', 2, FORCE_GRADES),
                 BitField('touch_right', 2, FORCE_GRADES)),
    BitLayout.of(BitField('move', 1, ('stop', 'move')), BitField('direction', 3, DIRECTIONS)),
)

TASK_SPECS = {spec.task: spec for spec in (COLLECTIVE, HAND)}


def spec_for_task(task: str) -> TableSpec:
    """The table spec of a task by name; ValueError names the known tasks."""
    try:
        return TASK_SPECS[task]
    except KeyError:
        raise ValueError(f'unknown task {task!r}; known tasks: {", ".join(sorted(TASK_SPECS))}') from None


@dataclass(frozen=True)
class TaskDefaults:
    """The paper's GA settings for a task."""

    generations: int
    mutation_rate: float


TASK_DEFAULTS = {
    'collective': TaskDefaults(generations=2000, mutation_rate=0.01),   # paper: 2,000 generations, Pm 1 %
    'hand': TaskDefaults(generations=1000, mutation_rate=0.10),         # paper: 1,000 generations, Pm 10 %
}
