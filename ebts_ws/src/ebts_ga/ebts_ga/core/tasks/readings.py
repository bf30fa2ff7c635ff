"""The structural readings of the paper's task models: each choice, its values, and the words it rests on.

A *reading* is a choice about how a task works that the paper does not
settle by a number (those are the lost numbers, see the tasks' parameter
comments) but that decides whether a behaviour it describes can happen.
Each is a parameter of its task (``TaskParams.READINGS`` names them with the
value every run had before it existed); this module says, once, what each
value means and which words of the paper choose the default. The report
(``ros2 run ebts_ga report``) prints it beside the values the runs used.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Reading:
    """One structural reading of a task model."""

    task: str
    name: str
    values: dict[str, str]  # value (as JSON text) -> what the model does under it
    default: str  # JSON text of the default value
    paper: tuple[str, ...]  # the paper's words it rests on
    why: str  # why the default, from those words (before any outcome was looked at)


READINGS: tuple[Reading, ...] = (
    Reading(
        'hand',
        'direction_frame',
        {
            '"finger"': "A2-A4 name directions in the fingertip's own finger frame: 000 along the finger's "
            'mounting direction (where its base joint points at zero, towards the middle of the hand)',
            '"world"': 'A2-A4 name world directions, 000 = +x, for every fingertip',
        },
        '"finger"',
        (
            'the multi-fingered hands grasped the object and transferred it',
            'Although this agent model is similar to that of the collective task, this object transfer task is '
            'accomplished only by contact force',
            'planar movement of fingers is assumed because grasping and manipulation movement of fingers is designed',
        ),
        'Every finger is the first one turned about the goal, and all fingertips share one table. In world '
        'directions every fingertip out of contact reads row 0 and moves the same way, so two opposed fingertips '
        'can never close on the object from two sides: no table could grasp. In the finger frame a row means the '
        "same movement to every finger, as a wheel command does to a robot's own body in the collective task, "
        "whose model the paper calls similar. The mounting direction rather than the base-to-tip direction: it is "
        "fixed (the frame in which the finger's joint angles are measured), so a row means one movement wherever "
        'the finger is.',
    ),
    Reading(
        'collective',
        'robot_contact',
        {
            '"block"': 'a robot cannot move another robot: a move that would run into one stops at contact, two '
            'robots whose moves meet both stop where they touch; robots still push the object',
            '"shove"': "each robot's velocity is set every frame and the physics resolves robot-robot contacts, so "
            'a robot shoves another aside with unlimited force',
        },
        '"block"',
        (
            'The IR sensors detect walls and other objects by Boolean values in the map field.',
            'In the case of four agents, the agents sometimes obstruct each other.',
            'the collective robots could convey an object to a goal through cooperative work',
        ),
        'Robots are obstacles to each other: their sensors detect them as such, and four robots "obstruct each '
        'other". A robot that shoves any other aside with unlimited force is never obstructed, and a team gains '
        'nothing from cooperating that one robot could not do. A move that stops at contact rather than a finite '
        'motor force: the paper\'s robots move by speed levels ("stop, slow, medium and fast") on a field of '
        'pixels, and it gives no force or mass for a force model to take its numbers from.',
    ),
    Reading(
        'collective',
        'photo_occlusion',
        {
            'false': 'the photo sensors see a light source through robots',
            'true': 'a robot between a photo sensor and a light source hides it',
        },
        'false',
        (
            'The photo sensors detect the light intensity of the fixed range that is irradiated by the '
            'transportation object and the goal.',
        ),
        'The text says what the photo sensors detect and within which range, and nothing of what blocks light; '
        'it does not decide this, so it stays a sensitivity reading with the default of the first model.',
    ),
)
