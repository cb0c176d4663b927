"""RViz markers for obstacles and plans (``visualization_msgs/MarkerArray``).

Obstacles are anything with ``id``, ``polygon``, ``velocity`` and ``static``
(the engine's ``Obstacle`` or a decoded message), discs anything with ``id``,
``center``, ``radius``, ``velocity`` and ``static``.  Each frame's array starts
with a DELETEALL marker, so obstacles that disappear do not linger in RViz.
"""

from __future__ import annotations

from typing import Iterable

from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA, Header
from visualization_msgs.msg import Marker, MarkerArray

MOVING_COLOUR = ColorRGBA(r=0.85, g=0.33, b=0.10, a=1.0)
STATIC_COLOUR = ColorRGBA(r=0.35, g=0.35, b=0.35, a=1.0)
PLAN_COLOUR = ColorRGBA(r=0.0, g=0.45, b=0.74, a=1.0)
ARROW_SECONDS = 5.0  # a velocity arrow shows where the obstacle will be in this many seconds


def _point(x: float, y: float) -> Point:
    return Point(x=float(x), y=float(y), z=0.0)


def _marker(header: Header, ns: str, marker_id: int, kind: int, colour: ColorRGBA, width: float) -> Marker:
    m = Marker(header=header, ns=ns, id=marker_id, type=kind, action=Marker.ADD, color=colour)
    m.pose.orientation.w = 1.0
    m.scale.x = width
    if kind in (Marker.ARROW, Marker.SPHERE_LIST):
        m.scale.y = m.scale.z = 2 * width
    return m


def _delete_all(header: Header) -> Marker:
    return Marker(header=header, action=Marker.DELETEALL)


def obstacle_markers(obstacles: Iterable, header: Header, discs: Iterable = ()) -> MarkerArray:
    """One closed outline per obstacle, one flat cylinder per disc, and a velocity arrow for each moving one."""
    markers = [_delete_all(header)]
    for i, obs in enumerate(obstacles):
        colour = STATIC_COLOUR if obs.static else MOVING_COLOUR
        outline = _marker(header, "obstacles", i, Marker.LINE_STRIP, colour, 0.02)
        outline.points = [_point(x, y) for x, y in (*obs.polygon, obs.polygon[0])]
        outline.text = str(obs.id)
        markers.append(outline)
        if not obs.static:
            cx = sum(p[0] for p in obs.polygon) / len(obs.polygon)
            cy = sum(p[1] for p in obs.polygon) / len(obs.polygon)
            markers.append(_velocity_arrow(header, "velocities", i, (cx, cy), obs.velocity, colour))
    for i, disc in enumerate(discs):
        colour = STATIC_COLOUR if disc.static else MOVING_COLOUR
        body = _marker(header, "discs", i, Marker.CYLINDER, colour, 2 * disc.radius)
        body.scale.y, body.scale.z = 2 * disc.radius, 0.05
        body.pose.position = _point(*disc.center)
        body.text = str(disc.id)
        markers.append(body)
        if not disc.static:
            markers.append(_velocity_arrow(header, "disc_velocities", i, disc.center, disc.velocity, colour))
    return MarkerArray(markers=markers)


def _velocity_arrow(header: Header, ns: str, marker_id: int, origin, velocity, colour: ColorRGBA) -> Marker:
    """An arrow from ``origin`` to where ``velocity`` takes it in ``ARROW_SECONDS``."""
    (x, y), (vx, vy) = origin, velocity
    arrow = _marker(header, ns, marker_id, Marker.ARROW, colour, 0.015)
    arrow.points = [_point(x, y), _point(x + ARROW_SECONDS * vx, y + ARROW_SECONDS * vy)]
    return arrow


def plan_markers(waypoints, header: Header, collision_free: bool) -> MarkerArray:
    """The planned path as a line and its waypoints as dots (red when it collides)."""
    colour = PLAN_COLOUR if collision_free else ColorRGBA(r=0.9, g=0.1, b=0.1, a=1.0)
    line = _marker(header, "plan", 0, Marker.LINE_STRIP, colour, 0.02)
    dots = _marker(header, "plan", 1, Marker.SPHERE_LIST, colour, 0.02)
    line.points = dots.points = [_point(x, y) for x, y in waypoints]
    return MarkerArray(markers=[_delete_all(header), line, dots])
