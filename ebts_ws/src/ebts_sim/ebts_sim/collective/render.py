"""Drawing one frame of a collective-task trace (see ebts_sim.render)."""

from __future__ import annotations

import math

from PIL import ImageDraw

from ebts_ga.core.tasks.collective import CollectiveParams

from ..batch_evaluator import EpisodeTrace
from ..render import AGENT_COLOURS, GOAL_STYLE, DrawFrame, View, draw_trails_and_object


def view_for(params: CollectiveParams, pixels: int = 360) -> View:
    """A view that shows the whole field and its walls."""
    return View(params.field_half_size + params.wall_thickness, pixels)


def collective_drawer(params: CollectiveParams) -> DrawFrame:
    """A draw function for ``render_strip``/``render_gif`` of this task."""

    def draw(d: ImageDraw.ImageDraw, trace: EpisodeTrace, frame: int, view: View) -> None:
        p = params
        h = p.field_half_size
        d.rectangle(
            [*view.xy(-h, h), *view.xy(h, -h)], outline='#444444', width=max(2, int(p.wall_thickness * view.scale))
        )
        for e in range(p.goal_count):
            gx, gy = p.goal(e)
            view.circle(d, gx, gy, p.goal_radius, outline='#dddddd')
        snap = trace.frames[frame]
        view.circle(d, snap['goal'][0], snap['goal'][1], p.goal_radius, **GOAL_STYLE)
        draw_trails_and_object(d, trace, frame, view, 'robots', p.object_radius)
        ir = trace.frames[min(frame + 1, len(trace.frames) - 1)].get('ir_range')
        for k, ((x, y), heading) in enumerate(zip(snap['robots'], snap['heading'], strict=True)):
            for j, angle in enumerate(p.ir_angles_deg):
                a = heading + math.radians(angle)
                reach = p.ir_range if ir is None else float(ir[k][j])
                hit = ir is not None and reach < p.ir_range
                r0, r1 = p.robot_radius, p.robot_radius + reach
                d.line(
                    [
                        view.xy(x + r0 * math.cos(a), y + r0 * math.sin(a)),
                        view.xy(x + r1 * math.cos(a), y + r1 * math.sin(a)),
                    ],
                    fill='#e41a1c' if hit else '#bbbbbb',
                    width=1,
                )
            view.circle(d, x, y, p.robot_radius, fill=AGENT_COLOURS[k % 8], outline='black')
            d.line(
                [
                    view.xy(x, y),
                    view.xy(x + p.robot_radius * math.cos(heading), y + p.robot_radius * math.sin(heading)),
                ],
                fill='white',
                width=2,
            )
            d.text(view.xy(x - 4, y + 6), str(k + 1), fill='white')

    return draw
