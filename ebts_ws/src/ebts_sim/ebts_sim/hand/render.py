"""Drawing one frame of a hand-task trace (see ebts_sim.render)."""

from __future__ import annotations

import math

from PIL import ImageDraw

from ebts_ga.core.tasks.hand import HandParams

from ..batch_evaluator import EpisodeTrace
from ..render import AGENT_COLOURS, GOAL_STYLE, DrawFrame, View, draw_trails_and_object

GRADE_COLOURS = ('#ffffff', '#ffe066', '#ff9f1c', '#e63946')  # none, light, medium, strong


def view_for(params: HandParams, pixels: int = 360) -> View:
    """A view of the central 600 x 600 px, where the fingers work."""
    return View(300.0, pixels)


def hand_drawer(params: HandParams) -> DrawFrame:
    """A draw function for ``render_strip``/``render_gif`` of this task."""

    def draw(d: ImageDraw.ImageDraw, trace: EpisodeTrace, frame: int, view: View) -> None:
        p = params
        view.circle(d, 0.0, 0.0, p.goal_radius, **GOAL_STYLE)
        for e in range(p.start_count):
            x, y = p.object_start(e)
            view.circle(d, x, y, 3, fill='#cccccc')
        snap = trace.frames[frame]
        draw_trails_and_object(d, trace, frame, view, 'tips', p.object_radius)
        for k, (base, elbow, tip, distal) in enumerate(
            zip(snap['bases'], snap['elbows'], snap['tips'], snap['distal'], strict=True)
        ):
            colour = AGENT_COLOURS[k % 8]
            d.line([view.xy(*base), view.xy(*elbow), view.xy(*tip)], fill=colour, width=5)
            view.circle(d, base[0], base[1], 8, fill='#444444')
            view.circle(d, elbow[0], elbow[1], 5, fill=colour)
            view.circle(d, tip[0], tip[1], p.fingertip_radius, fill=colour, outline='black')
            for j, angle in enumerate(p.element_angles_deg):
                a = distal + math.radians(angle)
                ex = tip[0] + p.fingertip_radius * math.cos(a)
                ey = tip[1] + p.fingertip_radius * math.sin(a)
                view.circle(d, ex, ey, 5, fill=GRADE_COLOURS[int(snap['grades'][k][j])], outline='black')

    return draw
