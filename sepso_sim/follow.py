"""A robot that follows a planned path: where it is after driving a given distance along it."""

from __future__ import annotations

import numpy as np


def advance_along(path: np.ndarray, distance: float) -> np.ndarray:
    """The point ``distance`` metres along the polyline ``path`` ``(P, 2)`` from its first point.

    Stops at the last point when the path is shorter than ``distance``; a path
    of one point (or none moving) leaves the robot where it is.
    """
    path = np.asarray(path, dtype=np.float64).reshape(-1, 2)
    if len(path) < 2 or distance <= 0.0:
        return path[0].copy()
    seg = np.linalg.norm(np.diff(path, axis=0), axis=1)  # (P - 1,)
    ends = np.cumsum(seg)  # (P - 1,) distance at the end of each segment
    if distance >= ends[-1]:
        return path[-1].copy()
    i = int(np.searchsorted(ends, distance, side="right"))
    before = ends[i] - seg[i]
    t = (distance - before) / seg[i] if seg[i] > 0 else 0.0
    return path[i] + t * (path[i + 1] - path[i])
