"""An independent collision check with shapely, kept apart from the engine's own geometry."""

from __future__ import annotations

from typing import Iterable

from shapely.geometry import LineString, Point, Polygon


def path_collides(waypoints, polygons: Iterable, radius: float = 0.0, discs: Iterable = ()) -> bool:
    """True if the polyline touches, crosses or enters any polygon inflated by ``radius``, or comes within
    ``radius`` of a disc (anything with ``center`` and ``radius``); exact distances, no buffered circles."""
    pts = [tuple(p) for p in waypoints]
    line = LineString(pts) if len(pts) > 1 else Point(pts[0])
    for poly in polygons:
        shape = Polygon(poly)
        if radius > 0 and line.distance(shape) <= radius:
            return True
        if radius <= 0 and line.intersects(shape):
            return True
    return any(line.distance(Point(d.center)) <= d.radius + radius for d in discs)
