"""Top-down pictures of evaluations: a strip of frames like the paper's Fig. 11, and a GIF.

A task supplies ``draw(image_draw, trace, frame_index, view)``; this module
lays out the panels, the labels and the animation.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from PIL import Image, ImageDraw

from .batch_evaluator import EpisodeTrace

DEFAULT_STRIP_FRAMES = (1, 30, 60, 90, 120, 150, 180, 270)


@dataclass(frozen=True)
class View:
    """Maps task coordinates [px, origin at the centre, y up] to image pixels."""

    half_size: float  # task units from the centre to the image edge
    pixels: int = 360  # image width and height

    @property
    def scale(self) -> float:
        """Image pixels per task unit."""
        return self.pixels / (2 * self.half_size)

    def xy(self, x: float, y: float) -> tuple[float, float]:
        """Image coordinates of a task point."""
        return (self.pixels / 2 + x * self.scale, self.pixels / 2 - y * self.scale)

    def circle(self, draw: ImageDraw.ImageDraw, x: float, y: float, r: float, **style: Any) -> None:
        """Draw a circle of task radius ``r`` at task point (x, y)."""
        cx, cy = self.xy(x, y)
        rr = r * self.scale
        draw.ellipse([cx - rr, cy - rr, cx + rr, cy + rr], **style)


AGENT_COLOURS = ('#1f77b4', '#2ca02c', '#9467bd', '#8c564b', '#e377c2', '#17becf', '#bcbd22', '#7f7f7f')
GOAL_STYLE: dict[str, Any] = {'fill': '#fff3a0', 'outline': '#c9a800', 'width': 2}


def draw_trails_and_object(
    draw: ImageDraw.ImageDraw, trace: EpisodeTrace, frame: int, view: View, agents_key: str, object_radius: float
) -> None:
    """The object's and each agent's path up to ``frame``, then the object itself."""
    history = trace.frames[: frame + 1]
    if len(history) > 1:
        draw.line([view.xy(*s['object']) for s in history], fill='#f4a460', width=2)
        for k in range(len(history[-1][agents_key])):
            draw.line([view.xy(*s[agents_key][k]) for s in history], fill=AGENT_COLOURS[k % 8], width=1)
    ox, oy = history[-1]['object']
    view.circle(draw, ox, oy, object_radius, fill='#ff8c00', outline='#b35900', width=2)


DrawFrame = Callable[[ImageDraw.ImageDraw, EpisodeTrace, int, View], None]


def render_frame(trace: EpisodeTrace, frame: int, draw_frame: DrawFrame, view: View) -> Image.Image:
    """One frame of a trace as an RGB image, labelled with its frame number."""
    image = Image.new('RGB', (view.pixels, view.pixels), 'white')
    draw = ImageDraw.Draw(image)
    draw_frame(draw, trace, frame, view)
    draw.rectangle([4, 4, 66, 16], fill='white')
    draw.text((6, 4), f'frame {frame}', fill='black')
    return image


def render_strip(
    trace: EpisodeTrace,
    draw_frame: DrawFrame,
    view: View,
    path: str | os.PathLike[str],
    frames: Sequence[int] = DEFAULT_STRIP_FRAMES,
    title: str = '',
) -> Path:
    """A horizontal strip of frames (paper Fig. 11 style) as PNG."""
    last = len(trace.frames) - 1
    frames = [min(f, last) for f in frames]
    panels = [render_frame(trace, f, draw_frame, view) for f in frames]
    gap, top = 6, 22
    strip = Image.new('RGB', (len(panels) * (view.pixels + gap) - gap, view.pixels + top), 'white')
    ImageDraw.Draw(strip).text((4, 4), title or f'genome {trace.genome_index}, episode {trace.episode}', fill='black')
    for i, panel in enumerate(panels):
        strip.paste(panel, (i * (view.pixels + gap), top))
    path = Path(path)
    strip.save(path)
    return path


def render_gif(
    trace: EpisodeTrace,
    draw_frame: DrawFrame,
    view: View,
    path: str | os.PathLike[str],
    every: int = 3,
    frame_ms: int = 60,
) -> Path:
    """The whole episode as an animated GIF (every ``every``-th frame)."""
    indices = list(range(0, len(trace.frames), every))
    if indices[-1] != len(trace.frames) - 1:
        indices.append(len(trace.frames) - 1)
    images = [render_frame(trace, f, draw_frame, view).convert('P', palette=Image.Palette.ADAPTIVE) for f in indices]
    path = Path(path)
    images[0].save(path, save_all=True, append_images=images[1:], duration=frame_ms, loop=0)
    return path
