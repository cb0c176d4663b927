"""An independent collision check with shapely, kept apart from the engine's own geometry."""

from __future__ import annotations

from typing import Iterable

import numpy as np
from shapely.geometry import LineString, Point, Polygon, box
from shapely.ops import unary_union


def occupied_cells(grid):
    """A map's occupied cells (``GridMap``) as one shapely geometry, row runs merged; everything off the map too."""
    x0, y0, r = grid.origin[0], grid.origin[1], grid.resolution
    boxes = []
    for row, cells in enumerate(grid.occupied):
        edges = np.flatnonzero(np.diff(np.concatenate([[0], cells.astype(np.int8), [0]])))  # run starts and ends
        boxes += [box(x0 + a * r, y0 + row * r, x0 + b * r, y0 + (row + 1) * r) for a, b in edges.reshape(-1, 2)]
    bounds = grid.bounds
    rim = box(bounds.xmin - 1, bounds.ymin - 1, bounds.xmax + 1, bounds.ymax + 1).difference(
        box(bounds.xmin, bounds.ymin, bounds.xmax, bounds.ymax))
    return unary_union(boxes + [rim])


def path_collides(waypoints, polygons: Iterable, radius: float = 0.0, discs: Iterable = (), walls=None) -> bool:
    """True if the polyline touches, crosses or enters any polygon inflated by ``radius``, comes within
    ``radius`` of a disc (anything with ``center`` and ``radius``) or of ``walls`` (a map's
    :func:`occupied_cells`); exact distances, no buffered circles."""
    pts = [tuple(p) for p in waypoints]
    line = LineString(pts) if len(pts) > 1 else Point(pts[0])
    for poly in polygons:
        shape = Polygon(poly)
        if radius > 0 and line.distance(shape) <= radius:
            return True
        if radius <= 0 and line.intersects(shape):
            return True
    if walls is not None and line.distance(walls) <= radius:
        return True
    return any(line.distance(Point(d.center)) <= d.radius + radius for d in discs)
