"""A robot that follows a planned path: where it is, and what is left of the path, after driving along it."""

from __future__ import annotations

import numpy as np


def remaining_after(path: np.ndarray, distance: float) -> np.ndarray:
    """What is left of the polyline ``path`` ``(P, 2)`` after driving ``distance`` metres from its first point.

    The result ``(K, 2)`` starts at the robot's new position, followed by the
    points still ahead.  Driving past the end stops at the last point; a path
    of one point (or none moving) leaves the robot where it is.
    """
    path, i, here = _split(path, distance)
    return np.vstack([here, path[i + 1:]])


def driven_along(path: np.ndarray, distance: float) -> np.ndarray:
    """The polyline ``(K, 2)`` the robot drives over those ``distance`` metres: ``path``'s start, its corners, the new position."""
    path, i, here = _split(path, distance)
    return np.vstack([path[:i + 1], here]) if i < len(path) - 1 else path.copy()  # past the end: the whole path


def advance_along(path: np.ndarray, distance: float) -> np.ndarray:
    """The point ``distance`` metres along the polyline ``path`` ``(P, 2)`` from its first point."""
    return _split(path, distance)[2][0]


def _split(path, distance: float) -> tuple[np.ndarray, int, np.ndarray]:
    """``path`` as ``(P, 2)`` floats, the segment ``i`` the robot ends on and its position there ``(1, 2)``."""
    path = np.asarray(path, dtype=np.float64).reshape(-1, 2)
    if len(path) < 2 or distance <= 0.0:
        return path, 0, path[:1].copy()
    seg = np.linalg.norm(np.diff(path, axis=0), axis=1)  # (P - 1,)
    ends = np.cumsum(seg)  # (P - 1,) distance at the end of each segment
    if distance >= ends[-1]:
        return path, len(path) - 1, path[-1:].copy()
    i = int(np.searchsorted(ends, distance, side="right"))
    before = ends[i] - seg[i]
    t = (distance - before) / seg[i] if seg[i] > 0 else 0.0
    return path, i, (path[i] + t * (path[i + 1] - path[i]))[None]
