"""The live world as visualization_msgs/MarkerArray, all in frame ``world`` (no transform tree needed)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from builtin_interfaces.msg import Duration
from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from ebts_ga.core.tasks import CollectiveParams, HandParams

GREY, ORANGE, YELLOW, RED, BLUE = (0.5, 0.5, 0.5), (1.0, 0.55, 0.0), (1.0, 0.95, 0.6), (0.9, 0.1, 0.1), (0.1, 0.45, 0.8)
GRADE_COLOURS = ((1.0, 1.0, 1.0), (1.0, 0.88, 0.4), (1.0, 0.62, 0.11), (0.9, 0.22, 0.27))


def _colour(rgb: tuple[float, float, float], alpha: float = 1.0) -> ColorRGBA:
    return ColorRGBA(r=rgb[0], g=rgb[1], b=rgb[2], a=alpha)


def _marker(stamp: Any, ns: str, mid: int, kind: int, rgb: tuple[float, float, float], alpha: float = 1.0) -> Marker:
    m = Marker()
    m.header.stamp, m.header.frame_id = stamp, 'world'
    m.ns, m.id, m.type, m.action = ns, mid, kind, Marker.ADD
    m.pose.orientation.w = 1.0
    m.color = _colour(rgb, alpha)
    m.lifetime = Duration(sec=0)
    return m


def _disk(
    stamp: Any,
    ns: str,
    mid: int,
    xy: Any,
    radius_m: float,
    rgb: tuple[float, float, float],
    alpha: float = 1.0,
    height: float = 0.02,
) -> Marker:
    m = _marker(stamp, ns, mid, Marker.CYLINDER, rgb, alpha)
    m.pose.position.x, m.pose.position.y = float(xy[0]), float(xy[1])
    m.scale.x = m.scale.y = 2 * radius_m
    m.scale.z = height
    return m


def _point(x: float, y: float) -> Point:
    return Point(x=float(x), y=float(y), z=0.0)


def world_markers(task: str, params: Any, state: dict[str, Any], bits: np.ndarray, stamp: Any) -> MarkerArray:
    """Markers of the arena now: agents, sensors (lit by their bits), object and goal."""
    s = float(params.metres_per_px)
    out = MarkerArray()
    goal = np.asarray(state['goal']) * s
    goal_radius = float(params.goal_radius) * s
    out.markers.append(_disk(stamp, 'goal', 0, goal, goal_radius, YELLOW, 0.6, 0.005))
    out.markers.append(
        _disk(stamp, 'object', 0, np.asarray(state['object']) * s, float(params.object_radius) * s, ORANGE)
    )
    if isinstance(params, CollectiveParams):
        h = params.field_half_size * s
        walls = _marker(stamp, 'walls', 0, Marker.LINE_STRIP, GREY)
        walls.scale.x = params.wall_thickness * s
        walls.points = [_point(x, y) for x, y in ((-h, -h), (h, -h), (h, h), (-h, h), (-h, -h))]
        out.markers.append(walls)
        rays = _marker(stamp, 'ir', 0, Marker.LINE_LIST, RED)
        rays.scale.x = 0.01
        for i, ((x, y), heading) in enumerate(zip(state['robots'], state['heading'], strict=True)):
            out.markers.append(_disk(stamp, 'robots', i, (x * s, y * s), params.robot_radius * s, BLUE, 1.0, 0.1))
            for j, angle in enumerate(params.ir_angles_deg):
                a = float(heading) + math.radians(angle)
                r0, r1 = params.robot_radius, params.robot_radius + params.ir_range
                rays.points += [
                    _point((x + r0 * math.cos(a)) * s, (y + r0 * math.sin(a)) * s),
                    _point((x + r1 * math.cos(a)) * s, (y + r1 * math.sin(a)) * s),
                ]
                lit = _colour(RED if bits[i][j] else GREY)
                rays.colors += [lit, lit]
        out.markers.append(rays)
        cones = _marker(stamp, 'photo', 0, Marker.LINE_LIST, YELLOW)
        cones.scale.x = 0.006
        reach = params.photo_range
        for i, ((x, y), heading) in enumerate(zip(state['robots'], state['heading'], strict=True)):
            for j, axis in enumerate(params.photo_axes_deg):
                lit = _colour(YELLOW if bits[i][3 + j] else GREY, 0.8)
                for edge in (-params.photo_half_width_deg, params.photo_half_width_deg):
                    a = float(heading) + math.radians(axis + edge)
                    cones.points += [
                        _point(x * s, y * s),
                        _point((x + reach * math.cos(a)) * s, (y + reach * math.sin(a)) * s),
                    ]
                    cones.colors += [lit, lit]
        out.markers.append(cones)
    elif isinstance(params, HandParams):
        for i, (base, elbow, tip) in enumerate(zip(state['bases'], state['elbows'], state['tips'], strict=True)):
            finger = _marker(stamp, 'fingers', i, Marker.LINE_STRIP, BLUE)
            finger.scale.x = 0.08
            finger.points = [_point(*(np.asarray(p) * s)) for p in (base, elbow, tip)]
            out.markers.append(finger)
            r = params.fingertip_radius
            out.markers.append(_disk(stamp, 'tips', i, np.asarray(tip) * s, r * s, BLUE, 1.0, 0.1))
            for j, angle in enumerate(params.element_angles_deg):  # the three tactile elements, lit by grade
                a = float(state['distal'][i]) + math.radians(angle)
                xy = ((tip[0] + r * math.cos(a)) * s, (tip[1] + r * math.sin(a)) * s)
                colour = GRADE_COLOURS[int(state['grades'][i][j])]
                out.markers.append(_disk(stamp, 'tactile', 3 * i + j, xy, 0.3 * r * s, colour, 1.0, 0.12))
    return out
