"""Batched path/polygon geometry: path length and the exact contact count.

Paths are evaluated in "lane" layout: coordinates ``px, py`` shaped ``(P, B)``
for ``B`` paths of ``P`` points (start and goal included), so the path axis is
innermost and every test below is one full-width SIMD lane on CPU (or one
coalesced thread on CUDA) once ``torch.compile`` fuses it.  Obstacles come as
one flat list of ``E`` directed edges ``c -> d`` of counter-clockwise polygons,
padded with zero-length edges that ``edge_valid`` masks out
(:class:`sepso_planner.scene.SceneTensors`).
"""

from __future__ import annotations

import torch

# Distances closer than this (metres) count as touching, so float round-off
# on a path exactly through a vertex or along an edge still counts as contact.
CONTACT_TOLERANCE = 1e-5


def path_length_lanes(px: torch.Tensor, py: torch.Tensor) -> torch.Tensor:
    """Polyline length of each path: ``(P, B) -> (B,)``."""
    dx, dy = px[1:] - px[:-1], py[1:] - py[:-1]  # (S, B)
    return (dx * dx + dy * dy).sqrt().sum(0)


def contact_count_lanes(
    px: torch.Tensor,
    py: torch.Tensor,
    edge_c: torch.Tensor,
    edge_d: torch.Tensor,
    edge_valid: torch.Tensor,
    radius: float,
) -> torch.Tensor:
    """Count the collisions of each path with the obstacles inflated by ``radius``.

    This is the one exact collision check of the package: a path is
    collision-free if and only if its count is 0.  The count is the number of
    (path segment, obstacle edge) pairs that properly cross or come within
    ``radius`` of each other (touching included), plus, for every path point,
    the number of polygons containing it, which catches a segment lying
    wholly inside an obstacle (and grades how deep a path is in one).  For
    ``radius == 0`` and paths in general position it equals the paper's
    crossing count Q.

    Two segments are within ``r`` iff they properly cross or an endpoint of
    one is within ``r`` of the other.  Everything is computed per (segment,
    edge) pair and summed at once, so no ``(P, E, B)`` buffer is stored: the
    segment's start point against the edge (and its winding), the edge's
    start vertex against the segment (its end vertex is the next edge's
    start); the path's last point is tested on its own.

    Args:
        px, py: ``(P, B)`` path coordinates, lane layout.
        edge_c, edge_d: ``(E, 2)`` edge start and end vertices.
        edge_valid: ``(E,)`` bool, True for real edges.
        radius: robot radius (clearance), same unit as the coordinates.
    Returns:
        ``(B,)`` float tensor of counts.
    """
    reach2 = (radius + CONTACT_TOLERANCE) ** 2
    cx, cy = edge_c[None, :, 0, None], edge_c[None, :, 1, None]  # (1, E, 1)
    dy = edge_d[None, :, 1, None]  # (1, E, 1) exact, so neighbouring edges agree on a vertex's side of a ray
    ex, ey = edge_d[None, :, 0, None] - cx, dy - cy  # (1, E, 1) edge vectors
    ee = ex * ex + ey * ey
    # Kept as float: inductor vectorises a float buffer far better than a bool one.
    valid = edge_valid.to(px.dtype)[None, :, None]  # (1, E, 1)

    def near_edge(qx, qy):
        """Point q ``(K, 1, B)`` against each edge: within reach (float), and its winding term, ``(K, E, B)``."""
        qcx, qcy = qx - cx, qy - cy  # (K, E, B)
        t = ex * qcy - ey * qcx
        dot = ex * qcx + ey * qcy
        near = ((t * t <= reach2 * ee) & (dot >= 0) & (dot <= ee)) | (qcx * qcx + qcy * qcy <= reach2)
        # Winding number around counter-clockwise polygons (ray towards +x):
        # summed over all edges, the number of polygons that contain q.
        up = ((cy <= qy) & (dy > qy) & (t > 0)).to(qx.dtype)
        down = ((dy <= qy) & (cy > qy) & (t < 0)).to(qx.dtype)
        return near.to(qx.dtype) * valid + up - down, t

    ax, ay = px[:-1, None, :], py[:-1, None, :]  # (S, 1, B) segment starts
    ux, uy = px[1:, None, :] - ax, py[1:, None, :] - ay  # (S, 1, B) segment vectors
    uu = ux * ux + uy * uy
    point_a, t_a = near_edge(ax, ay)  # (S, E, B)
    # Proper crossings: the edge's ends strictly on opposite sides of the
    # segment's line, and the segment's ends strictly on opposite sides of
    # the edge's (d = c + e and b = a + u give the far-end sides from k).
    acx, acy = cx - ax, cy - ay  # (S, E, B)
    s_c = ux * acy - uy * acx
    k = ux * ey - uy * ex
    proper = (s_c * (s_c + k) < 0) & (t_a * (t_a - k) < 0)
    # Edge start vertex within reach of the segment's interior (a zero-length
    # segment has none; its point is tested as a path point).
    dot_c = ux * acx + uy * acy
    near_c = (s_c * s_c <= reach2 * uu) & (dot_c >= 0) & (dot_c <= uu) & (uu > 0)
    pair = (proper | near_c).to(px.dtype) * valid + point_a  # (S, E, B)
    point_last, _ = near_edge(px[-1:, None, :], py[-1:, None, :])  # (1, E, B)
    return pair.sum(dim=(0, 1)) + point_last.sum(dim=(0, 1))


def to_lanes(points: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """``(B, P, 2)`` paths to contiguous lane coordinates ``(P, B)`` each."""
    return points[..., 0].T.contiguous(), points[..., 1].T.contiguous()


def contact_count(points: torch.Tensor, scene_tensors, radius: float, kernel=contact_count_lanes) -> torch.Tensor:
    """:func:`contact_count_lanes` for paths ``(B, P, 2)`` and a ``SceneTensors``.

    ``kernel`` may be a ``torch.compile`` of :func:`contact_count_lanes`.
    """
    px, py = to_lanes(points)
    t = scene_tensors
    return kernel(px, py, t.edge_c, t.edge_d, t.edge_valid, radius)


def points_in_collision(points: torch.Tensor, scene_tensors, radius: float, kernel=contact_count_lanes) -> torch.Tensor:
    """True for each point ``(K, 2)`` inside or within ``radius`` of an obstacle."""
    single = points[:, None, :].expand(-1, 2, -1)  # (K, 2, 2) zero-length paths
    return contact_count(single, scene_tensors, radius, kernel) > 0
