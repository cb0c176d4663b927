"""A robot that follows a planned path: where it is, and what is left of the path, after driving along it."""

from __future__ import annotations

import numpy as np


def remaining_after(path: np.ndarray, distance: float) -> np.ndarray:
    """What is left of the polyline ``path`` ``(P, 2)`` after driving ``distance`` metres from its first point.

    The result ``(K, 2)`` starts at the robot's new position, followed by the
    points still ahead.  Driving past the end stops at the last point; a path
    of one point (or none moving) leaves the robot where it is.
    """
    path = np.asarray(path, dtype=np.float64).reshape(-1, 2)
    if len(path) < 2 or distance <= 0.0:
        return path.copy()
    seg = np.linalg.norm(np.diff(path, axis=0), axis=1)  # (P - 1,)
    ends = np.cumsum(seg)  # (P - 1,) distance at the end of each segment
    if distance >= ends[-1]:
        return path[-1:].copy()
    i = int(np.searchsorted(ends, distance, side="right"))
    before = ends[i] - seg[i]
    t = (distance - before) / seg[i] if seg[i] > 0 else 0.0
    return np.vstack([path[i] + t * (path[i + 1] - path[i]), path[i + 1 :]])


def advance_along(path: np.ndarray, distance: float) -> np.ndarray:
    """The point ``distance`` metres along the polyline ``path`` ``(P, 2)`` from its first point."""
    return remaining_after(path, distance)[0]
