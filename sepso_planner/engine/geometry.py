"""Batched path/polygon geometry: path length and the exact contact count.

Paths are evaluated in "lane" layout: coordinates ``px, py`` shaped ``(P, B)``
for ``B`` paths of ``P`` points (start and goal included), so the path axis is
innermost and every test below is one full-width SIMD lane on CPU (or one
coalesced thread on CUDA) once ``torch.compile`` fuses it.  Obstacles come as
one flat list of ``E`` directed edges ``c -> d`` of counter-clockwise polygons,
padded with zero-length edges that ``valid`` masks out (:class:`Edges`,
built by :class:`sepso_planner.engine.scene.SceneTensors`).

A disc obstacle (a person, as trackers report them) is one more row: a
zero-length edge at its centre whose ``reach`` is its radius.  Against a
zero-length edge the tests below reduce to the distance from each path
segment to that point, so a disc is exact and costs one row, where a polygon
around it would cost one per side and still cut its corners.
"""

from __future__ import annotations

from typing import NamedTuple

import torch

from . import native_contact

# Distances closer than this (metres) count as touching, so float round-off
# on a path exactly through a vertex or along an edge still counts as contact.
CONTACT_TOLERANCE = 1e-5


class GridField(NamedTuple):
    """A map's clearance grid on the planning device (:mod:`sepso_planner.engine.grid_map`), padded to ``C`` cells.

    The size and placement are tensors, so maps of any size up to the
    capacity run through one compiled step; only ``samples`` is compiled in.
    """

    clearance: torch.Tensor  # (C,) metres, the (H, W) grid row-major (row 0 at the lowest y), then padding
    origin: torch.Tensor  # (2,) metres: the lower-left corner of cell (0, 0)
    inv_resolution: torch.Tensor  # () cells per metre
    width: torch.Tensor  # () W, as a float
    height: torch.Tensor  # () H, as a float
    samples: int  # K samples per path segment


class Edges(NamedTuple):
    """The static world of one scene on the planning device: obstacle rows padded to a capacity ``E``, and the map."""

    c: torch.Tensor  # (E, 2) edge starts (a disc's centre)
    d: torch.Tensor  # (E, 2) edge ends (a disc's centre again)
    valid: torch.Tensor  # (E,) bool, False on padding
    reach: torch.Tensor  # (E,) clearance added to the robot radius: a disc's radius, 0 for polygon edges
    grid: GridField | None = None  # the map, when there is one


def path_length_lanes(px: torch.Tensor, py: torch.Tensor) -> torch.Tensor:
    """Polyline length of each path: ``(P, B) -> (B,)``."""
    dx, dy = px[1:] - px[:-1], py[1:] - py[:-1]  # (S, B)
    return (dx * dx + dy * dy).sqrt().sum(0)


def contact_count_lanes(px: torch.Tensor, py: torch.Tensor, edges: Edges, radius: float) -> torch.Tensor:
    """Count the collisions of each path with the obstacles inflated by ``radius``.

    This is the one exact collision check of the package: a path is
    collision-free if and only if its count is 0.  The count is the number of
    (path segment, obstacle edge) pairs that properly cross or come within
    ``radius`` of each other (touching included), plus, for every path point,
    the number of polygons containing it, which catches a segment lying
    wholly inside an obstacle (and grades how deep a path is in one).  For
    ``radius == 0`` and paths in general position it equals the paper's
    crossing count Q.  A disc row counts the segments that come within
    ``radius`` plus its own radius of its centre.

    Args:
        px, py: ``(P, B)`` path coordinates, lane layout.
        edges: the scene's rows, ``E`` of them.
        radius: robot radius (clearance), same unit as the coordinates.
    Returns:
        ``(B,)`` float tensor of counts.
    """
    if native_contact.applies(px, edges.c.shape[0]):  # the same counts, skipping pairs too far apart to touch
        count = native_contact.contact_count(px, py, edges.c, edges.d, edges.reach, edges.valid,
                                             torch.as_tensor(radius, dtype=px.dtype), CONTACT_TOLERANCE)
    else:
        count = contact_count_expression(px, py, edges, radius)
    return count if edges.grid is None else count + grid_contact_count_lanes(px, py, edges.grid, radius)


def contact_count_expression(px: torch.Tensor, py: torch.Tensor, edges: Edges, radius: float) -> torch.Tensor:
    """:func:`contact_count_lanes` without the map, as one tensor expression (CUDA, and the native kernel's reference)."""
    pair, point_last = contact_terms(px[:, None, :], py[:, None, :], edges, radius, radius)
    return pair.sum(dim=(0, 1)) + point_last.sum(dim=(0, 1))


def grid_contact_count_lanes(px: torch.Tensor, py: torch.Tensor, grid: GridField, radius: float) -> torch.Tensor:
    """Samples of each path ``(P, B)`` too close to the map's occupied cells, ``(B,)``; 0 means free of the map.

    Each segment gets ``K`` samples at the midpoints of ``K`` equal pieces, so
    every point of it is within ``spacing / 2`` of one; a sample counts when
    its cell's clearance is not above ``radius + spacing / 2``.  A point off
    the map has clearance 0.  Conservative by construction (the grid's
    clearance is a lower bound, and 1-Lipschitz in the point).
    """
    ax, ay = px[:-1], py[:-1]  # (S, B)
    ux, uy = px[1:] - ax, py[1:] - ay
    k = grid.samples
    t = (torch.arange(k, dtype=px.dtype, device=px.device) + 0.5).div(k)[:, None, None]  # (K, 1, 1)
    qx, qy = ax + t * ux, ay + t * uy  # (K, S, B)
    half_spacing = (ux * ux + uy * uy).sqrt() * (0.5 / k)  # (S, B)
    col = ((qx - grid.origin[0]) * grid.inv_resolution).floor()  # (K, S, B) as floats
    row = ((qy - grid.origin[1]) * grid.inv_resolution).floor()
    inside = (col >= 0) & (col < grid.width) & (row >= 0) & (row < grid.height)
    index = (torch.minimum(row.clamp_min(0), grid.height - 1) * grid.width
             + torch.minimum(col.clamp_min(0), grid.width - 1)).long()  # (K, S, B)
    clear = torch.where(inside, grid.clearance[index], torch.zeros_like(qx))
    return (clear <= radius + half_spacing + CONTACT_TOLERANCE).to(px.dtype).sum(dim=(0, 1))


def predicted_contact_count_lanes(
    px: torch.Tensor,
    py: torch.Tensor,
    edges: Edges,
    edge_v: torch.Tensor,
    radius: float,
    speed: float,
    horizon: float,
    spread: float = 0.0,
    near: float = 0.0,
) -> torch.Tensor:
    """Contacts of a robot driving each path at ``speed`` with obstacles moving at their velocities.

    The robot leaves the path's first point now and reaches point k at
    ``t_k = (length up to k) / speed``.  Over one segment both the robot and
    an obstacle move at constant velocity, so in the obstacle's own frame the
    robot moves along the straight segment from ``p_k - v·t_k`` to
    ``p_{k+1} - v·t_{k+1}``: the exact space-time test is the static test of
    that shifted segment against the obstacle as it is now.  At ``horizon``
    seconds each obstacle stops where it would be then, and the rest of the
    path is tested against it there (each point's time clamped to the
    horizon), so a path gains nothing by reaching a mover's track just after
    the horizon.  The one segment that the horizon cuts is tested as if its
    obstacle's shift grew evenly from its start to its end (which a point at
    the horizon would make exact).  (When
    the path was cut at the horizon instead, a robot facing a mover on its way
    "waited" on zig-zags that put the meeting just past the horizon, frame
    after frame: the closed loop's slowest episodes.)  ``spread`` (m/s) grows
    the clearance with time, ``radius + spread·t``, for obstacles that may
    not keep their velocities; a segment is tested with the clearance of its
    later end.  A contact of a segment that starts before ``near`` seconds
    (or of the last point, if reached by then) counts twice: an imminent
    meeting is one the next plans cannot undo, so even one of them weighs
    as two far ones (with β = 4: 16 times).

    Args:
        px, py: ``(P, B)`` path coordinates, lane layout.
        edges: the rows now, as for :func:`contact_count_lanes` (typically only those of
            moving obstacles, discs included).
        edge_v: ``(E, 2)`` velocity of each edge's obstacle, m/s.
        radius: robot radius; speed: robot speed, m/s; horizon: seconds; spread: m/s; near: seconds.
    Returns:
        ``(B,)`` float tensor of counts.
    """
    t = arrival_times(px, py, speed).clamp_max(horizon)  # (P, B) seconds
    return timed_contact_count_lanes(px, py, t, edges, edge_v, radius, spread, horizon, near)


def timed_contact_count_lanes(px, py, t, edges: Edges, edge_v, radius, spread, horizon, near) -> torch.Tensor:
    """:func:`predicted_contact_count_lanes` of a robot at ``(px, py)`` ``(P, B)`` at the times ``t`` ``(P, B)``.

    Each time at most ``horizon`` seconds; ``(B,)`` counts.
    """
    if native_contact.applies(px, edges.c.shape[0]):  # the same counts, skipping pairs too far apart to touch
        as_t = lambda v: torch.as_tensor(v, dtype=px.dtype)  # noqa: E731
        return native_contact.predicted_contact_count(px, py, t, edges.c, edges.d, edges.reach, edges.valid, edge_v,
                                                      as_t(radius), as_t(spread), as_t(horizon), as_t(near),
                                                      CONTACT_TOLERANCE)
    t = t[:, None, :]  # (P, 1, B)
    qx = px[:, None, :] - edge_v[None, :, 0, None] * t  # (P, E, B) in each obstacle's frame
    qy = py[:, None, :] - edge_v[None, :, 1, None] * t
    clearance = radius + spread * t  # (P, 1, B)
    pair, point_last = contact_terms(qx, qy, edges, clearance[1:], clearance[-1:])
    weight = 1.0 + (t < near).to(px.dtype)  # (P, 1, B): 2 where a segment (or the last point) comes before near
    return (pair * weight[:-1]).sum(dim=(0, 1)) + (point_last * weight[-1:]).sum(dim=(0, 1))


# The drive until the next plan is tested in this many equal pieces, each at the clearance of its later
# end: a staircase over the turn's cone, exact at each piece's end and at most a third of its growth over
# the whole drive too wide before it.
TURN_PIECES = 3
# ... with the path's first this many waypoints among the pieces' ends when the drive reaches them, so it
# follows the path round its corners there (the drive is 0.15 m in the closed loop, the waypoints about
# 0.4 m apart; a third corner within it would be cut by a chord).
TURN_CORNERS = 2


def turn_contact_count_lanes(
    px: torch.Tensor,
    py: torch.Tensor,
    edges: Edges,
    radius: float,
    speed: float,
    turn_speed: float,
    replan_s: float,
) -> torch.Tensor:
    """Contacts of the robot's drive until its next plan with wherever a mover that turns now could be.

    A moving obstacle may take a new velocity (up to ``turn_speed``) at
    once, and a replanning robot sees that only at its next plan,
    ``replan_s`` seconds on: until then it drives what it planned.  ``t``
    seconds from now such an obstacle is within ``turn_speed·t`` of where
    it is now, so the drive up to ``replan_s`` is tested against the
    obstacles as they are now with the clearance ``radius + turn_speed·t``,
    in :data:`TURN_PIECES` pieces, each at the clearance of its later end
    (:func:`timed_contact_count_lanes` with the obstacles standing), with
    the path's first :data:`TURN_CORNERS` waypoints among the pieces' ends.
    A waypoint past the drive's end repeats it: a contact there counts once
    more, as does one at a waypoint that falls on a piece's end.

    Args:
        px, py: ``(P, B)`` path coordinates, lane layout.
        edges: the moving obstacles' rows now.
        radius: robot radius; speed: robot speed, m/s; turn_speed: m/s; replan_s: seconds.
    Returns:
        ``(B,)`` float tensor of counts.
    """
    drive = speed * replan_s  # metres
    pieces = torch.arange(TURN_PIECES + 1, dtype=px.dtype, device=px.device)[:, None] / TURN_PIECES  # (K, 1)
    arc = arc_lengths(px, py)  # (P, B)
    corners = arc[1:TURN_CORNERS + 1]  # (M, B)
    at = torch.cat([(pieces * drive).expand(-1, px.shape[1]), corners.clamp_max(drive)]).sort(dim=0).values
    qx, qy = points_along(px, py, arc, at)  # (K + M, B) on the path
    standing = torch.zeros_like(edges.c)  # (E, 2) m/s
    t = (at / speed).clamp_max(replan_s)  # (K + M, B) seconds, past the path's end too (the robot stands there)
    return timed_contact_count_lanes(qx, qy, t, edges, standing, radius, turn_speed, replan_s, 0.0)


def points_along(px: torch.Tensor, py: torch.Tensor, arc: torch.Tensor,
                 lengths: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """The points ``(K, B)`` (x, then y) at arc lengths ``lengths`` ``(K, 1)`` or ``(K, B)`` along each path ``(P, B)``.

    ``arc`` is the paths' :func:`arc_lengths` (the caller has them already).
    A length past a path's end gives its last point.
    """
    at = torch.minimum(lengths.expand(-1, px.shape[1]), arc[-1:])  # (K, B)
    seg = (arc[None, 1:-1] < at[:, None]).sum(1)  # (K, B) index of the segment holding each length
    a, b = arc.gather(0, seg), arc.gather(0, seg + 1)
    frac = ((at - a) / (b - a).clamp_min(1e-12)).clamp(0.0, 1.0)
    x0, y0 = px.gather(0, seg), py.gather(0, seg)
    return x0 + frac * (px.gather(0, seg + 1) - x0), y0 + frac * (py.gather(0, seg + 1) - y0)


def arrival_times(px: torch.Tensor, py: torch.Tensor, speed: float) -> torch.Tensor:
    """When a robot leaving each path's first point now at ``speed`` reaches each point: ``(P, B) -> (P, B)`` s."""
    return arc_lengths(px, py) / speed


def arc_lengths(px: torch.Tensor, py: torch.Tensor) -> torch.Tensor:
    """The length of each path up to each of its points: ``(P, B) -> (P, B)`` metres."""
    dx, dy = px[1:] - px[:-1], py[1:] - py[:-1]  # (S, B)
    return torch.cat([torch.zeros_like(px[:1]), (dx * dx + dy * dy).sqrt().cumsum(0)])


def contact_terms(qx, qy, edges: Edges, segment_radius, last_radius):
    """Per (segment, edge) contact terms ``(S, E, B)`` and the last point's ``(1, E, B)``.

    Torch tensors, or numpy arrays throughout (the particle-by-particle
    DPPSO baseline evaluates one path at a time with numpy, so that it
    times the method and not one torch dispatch per particle).

    Path points come as ``(P, 1, B)`` (one path for every edge) or
    ``(P, E, B)`` (a path per edge, as seen from a moving obstacle).  Two
    segments are within ``r`` iff they properly cross or an endpoint of one
    is within ``r`` of the other.  Everything is computed per (segment, edge)
    pair and summed by the caller, so no larger buffer is stored: the
    segment's start point against the edge (and its winding), the edge's
    start vertex against the segment (its end vertex is the next edge's
    start); the path's last point is tested on its own.  The clearances are
    numbers, or tensors ``(S, 1, B)`` and ``(1, 1, B)`` of one per segment and
    for the last point; each row's ``reach`` is added to them.
    """
    extra = edges.reach[None, :, None] + CONTACT_TOLERANCE  # (1, E, 1)
    reach2 = (segment_radius + extra) ** 2  # (1, E, 1), or (S, E, B) with clearances per segment
    cx, cy = edges.c[None, :, 0, None], edges.c[None, :, 1, None]  # (1, E, 1)
    dy = edges.d[None, :, 1, None]  # (1, E, 1) exact, so neighbouring edges agree on a vertex's side of a ray
    ex, ey = edges.d[None, :, 0, None] - cx, dy - cy  # (1, E, 1) edge vectors
    ee = ex * ex + ey * ey
    # Kept as float: inductor vectorises a float buffer far better than a bool one.
    valid = _as_float(edges.valid, qx)[None, :, None]  # (1, E, 1)

    def near_edge(ox, oy, reach2):
        """Point o ``(K, 1|E, B)`` against each edge: within reach (float), and its winding term, ``(K, E, B)``."""
        ocx, ocy = ox - cx, oy - cy  # (K, E, B)
        t = ex * ocy - ey * ocx
        dot = ex * ocx + ey * ocy
        # A zero-length edge (ee == 0) is only its vertex: the line test would pass for every point.
        near = ((t * t <= reach2 * ee) & (dot >= 0) & (dot <= ee) & (ee > 0)) | (ocx * ocx + ocy * ocy <= reach2)
        # Winding number around counter-clockwise polygons (ray towards +x):
        # summed over all edges, the number of polygons that contain o.
        up = _as_float((cy <= oy) & (dy > oy) & (t > 0), ox)
        down = _as_float((dy <= oy) & (cy > oy) & (t < 0), ox)
        return _as_float(near, ox) * valid + up - down, t

    ax, ay = qx[:-1], qy[:-1]  # (S, 1|E, B) segment starts
    ux, uy = qx[1:] - ax, qy[1:] - ay  # (S, 1|E, B) segment vectors
    uu = ux * ux + uy * uy
    point_a, t_a = near_edge(ax, ay, reach2)  # (S, E, B)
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
    pair = _as_float(proper | near_c, qx) * valid + point_a  # (S, E, B)
    point_last, _ = near_edge(qx[-1:], qy[-1:], (last_radius + extra) ** 2)  # (1, E, B)
    return pair, point_last


def _as_float(mask, like):
    """Boolean ``mask`` in the float dtype of ``like``, for torch tensors and numpy arrays alike."""
    return mask.to(like.dtype) if isinstance(mask, torch.Tensor) else mask.astype(like.dtype)


def to_lanes(points: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """``(B, P, 2)`` paths to contiguous lane coordinates ``(P, B)`` each."""
    return points[..., 0].T.contiguous(), points[..., 1].T.contiguous()


def contact_count(points: torch.Tensor, edges: Edges, radius: float, kernel=contact_count_lanes) -> torch.Tensor:
    """:func:`contact_count_lanes` for paths ``(B, P, 2)``.

    ``kernel`` may be a ``torch.compile`` of :func:`contact_count_lanes`.
    """
    px, py = to_lanes(points)
    return kernel(px, py, edges, radius)


def points_in_collision(points: torch.Tensor, edges: Edges, radius: float, kernel=contact_count_lanes) -> torch.Tensor:
    """True for each point ``(K, 2)`` inside or within ``radius`` of an obstacle."""
    single = points[:, None, :].expand(-1, 2, -1)  # (K, 2, 2) zero-length paths
    return contact_count(single, edges, radius, kernel) > 0
