"""Shortcutting of a collision-free path: string pulling over its own points.

The swarm's best path zig-zags a little (each waypoint is a random search
variable).  Among the path's points, every straight chord that is itself
collision-free is a legal shortcut; the shortest chain of such chords from
start to goal (a tiny dynamic programme over ``P`` points) is never longer
than the original path and stays collision-free.  The waypoint count is kept
by spreading the dropped waypoints along the chain's chords.
"""

from __future__ import annotations

import numpy as np
import torch

from .geometry import contact_count, contact_count_lanes


def _free_chords(points: np.ndarray, scene_tensors, radius: float, dtype, kernel) -> np.ndarray:
    """``(P, P)`` bool: True where the straight chord between points i < j is collision-free."""
    p = len(points)
    i, j = np.triu_indices(p, k=1)
    chords = np.stack([points[i], points[j]], axis=1)  # (K, 2, 2)
    device = scene_tensors.edge_c.device
    counts = contact_count(torch.as_tensor(chords, dtype=dtype, device=device), scene_tensors, radius, kernel)
    free = np.zeros((p, p), dtype=bool)
    free[i, j] = (counts == 0).cpu().numpy()
    return free


def _shortest_chain(points: np.ndarray, free: np.ndarray) -> list[int]:
    """Indices of the shortest start-to-goal chain using only free chords."""
    p = len(points)
    dist = np.full(p, np.inf)
    parent = np.zeros(p, dtype=int)
    dist[0] = 0.0
    for j in range(1, p):
        for i in range(j):
            if free[i, j] or j == i + 1:
                d = dist[i] + float(np.hypot(*(points[j] - points[i])))
                if d < dist[j]:
                    dist[j], parent[j] = d, i
    chain = [p - 1]
    while chain[-1] != 0:
        chain.append(parent[chain[-1]])
    return chain[::-1]


def _respread(corners: np.ndarray, count: int) -> np.ndarray:
    """``count`` points on the polyline ``corners``, keeping every corner.

    Extra points go to the longest chords first, evenly spaced along them.
    """
    seg = np.hypot(*(corners[1:] - corners[:-1]).T)  # (C-1,)
    extra = np.zeros(len(seg), dtype=int)
    for _ in range(count - len(corners)):
        extra[np.argmax(seg / (extra + 1))] += 1
    out = [corners[0]]
    for k, n in enumerate(extra):
        t = np.arange(1, n + 2)[:, None] / (n + 1)
        out.extend(corners[k] + t * (corners[k + 1] - corners[k]))
    return np.array(out)


def shortcut_path(
    points: np.ndarray, scene_tensors, radius: float, dtype=torch.float32, kernel=contact_count_lanes
) -> np.ndarray:
    """A path with the same point count, never longer, free wherever the original's segments are."""
    free = _free_chords(points, scene_tensors, radius, dtype, kernel)
    chain = _shortest_chain(points, free)
    return _respread(points[chain], len(points))
