"""Exact shortest path among polygons: a reduced visibility graph rebuilt per frame, then Dijkstra.

The quality benchmark's reference optimum.  The obstacles are merged first
(shapely union, after inflation by the robot radius), so overlapping or
touching polygons form one obstacle with no crack between them; each
boundary ring is oriented with the obstacle on its left (outer rings
counter-clockwise, holes clockwise).  A shortest path between two
points among polygonal obstacles is a polyline that bends only at convex
obstacle vertices and, at each bend, wraps around its vertex (both of the
vertex's neighbours lie on one side of the path).  So the graph's nodes are
start, goal and the convex vertices of the merged obstacles, and its
edges are the pairs of nodes whose segment is tangent at its vertex ends and
does not enter any polygon's interior; touching a boundary and running along
an edge are allowed, so the optimum is the infimum of collision-free lengths.

Every segment test is vectorised over (segment, ring vertex) pairs, after
a slab test of each segment against each ring's bounding box.
Nothing is cached between calls: a moving scene pays the rebuild each frame.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np
import shapely
from shapely.geometry import Point, Polygon, box
from shapely.geometry.polygon import orient

EPS = 1e-9  # metres (and radians): closer than this is on the line, the vertex or the edge
CHUNK = 1 << 18  # (segment, vertex) pairs tested at once, to bound memory
ROUND_SEGMENTS = 8  # shapely quad_segs of the inflated corners
CIRCUMSCRIBED = 1 / math.cos(math.pi / (4 * ROUND_SEGMENTS))  # a round buffer grown this much encloses its circle
RIM = 1.0  # metres: the width of the obstacle round the bounds


@dataclass(frozen=True)
class Rings:
    """Boundary rings flattened into one vertex list; vertex ``i`` starts the edge to ``nxt[i]``."""

    xy: np.ndarray  # (V, 2) vertices, ring after ring, the obstacle on the left of each edge
    prv: np.ndarray  # (V,) index of the previous vertex in its ring
    nxt: np.ndarray  # (V,) index of the next vertex in its ring
    owner: np.ndarray  # (V,) ring index of each vertex
    offsets: np.ndarray  # (O + 1,) first vertex of each ring, then V
    lo: np.ndarray  # (O, 2) bounding-box corners of each ring
    hi: np.ndarray  # (O, 2)


@dataclass(frozen=True)
class ShortestPath:
    """The optimum: waypoints ``(P, 2)`` from start to goal and its length (metres)."""

    waypoints: np.ndarray
    length: float


def shortest_path(polygons: Sequence, start, goal, radius: float = 0.0, bounds=None) -> ShortestPath | None:
    """Shortest path from ``start`` to ``goal`` around ``polygons`` inflated by ``radius``; None if there is none.

    With ``bounds`` (anything with ``xmin``, ``ymin``, ``xmax``, ``ymax``) the
    path stays inside them too, as SEPSO's search box keeps its waypoints:
    everything outside is one more obstacle, not inflated.
    """
    obstacles = merged_obstacles(polygons, radius)
    if bounds is not None:
        inside = box(bounds.xmin, bounds.ymin, bounds.xmax, bounds.ymax)
        obstacles = shapely.union(obstacles, inside.buffer(RIM).difference(inside))
        shapely.prepare(obstacles)
    return shortest_around(obstacles, start, goal)


def shortest_around(obstacles, start, goal, blocked=None) -> ShortestPath | None:
    """Shortest path around merged, prepared ``obstacles`` (a shapely geometry); None if there is none.

    ``blocked(rings, a, b)`` says which segments enter an obstacle; the
    default is this module's exact test, :func:`segments_blocked`.
    """
    rings = make_rings(boundary_rings(obstacles))
    start, goal = np.asarray(start, dtype=np.float64), np.asarray(goal, dtype=np.float64)
    if shapely.contains_xy(obstacles, np.array([start[0], goal[0]]), np.array([start[1], goal[1]])).any():
        return None  # start or goal lies strictly inside an obstacle
    nodes, vertex_of = graph_nodes(rings, obstacles, start, goal)
    i, j = candidate_pairs(rings, nodes, vertex_of)
    free = ~(blocked or segments_blocked)(rings, nodes[i], nodes[j])
    order = dijkstra(len(nodes), i[free], j[free], np.linalg.norm(nodes[j[free]] - nodes[i[free]], axis=1))
    if order is None:
        return None
    waypoints = nodes[order]  # (P, 2)
    return ShortestPath(waypoints, float(np.linalg.norm(np.diff(waypoints, axis=0), axis=1).sum()))


def merged_obstacles(polygons: Sequence, radius: float):
    """The union of ``polygons`` grown by ``radius`` (when positive), prepared for point queries.

    The round buffer is a polygon circumscribing the true disc sum (its
    radius times :data:`CIRCUMSCRIBED`), so the optimum around it is at most
    a fraction of a percent of ``radius`` longer than the true one, never shorter.
    """
    union = shapely.union_all([Polygon(p) for p in polygons])
    if radius > 0:
        union = union.buffer(radius * CIRCUMSCRIBED, quad_segs=ROUND_SEGMENTS)
    shapely.prepare(union)
    return union


def disc_outline(centre, radius: float):
    """A polygon round the disc (shapely), its sides touching the circle from outside."""
    return Point(*centre).buffer(radius * CIRCUMSCRIBED, quad_segs=ROUND_SEGMENTS)


def boundary_rings(obstacles) -> list[np.ndarray]:
    """Every boundary ring ``(k, 2)`` of the merged obstacles, the obstacle on its left."""
    parts = getattr(obstacles, "geoms", [obstacles])
    rings = []
    for part in parts:
        if isinstance(part, Polygon) and not part.is_empty:
            part = orient(part, sign=1.0)
            rings += [np.asarray(r.coords[:-1]) for r in (part.exterior, *part.interiors)]
    return rings


def make_rings(rings: Sequence[np.ndarray]) -> Rings:
    """Flatten oriented ``rings`` into a :class:`Rings`."""
    sizes = np.array([len(p) for p in rings], dtype=np.int64)
    offsets = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
    owner = np.repeat(np.arange(len(rings)), sizes)
    local = np.arange(offsets[-1]) - offsets[owner]
    first = offsets[owner]
    xy = np.concatenate(rings) if rings else np.zeros((0, 2))
    lo = np.array([p.min(axis=0) for p in rings]).reshape(-1, 2)
    hi = np.array([p.max(axis=0) for p in rings]).reshape(-1, 2)
    return Rings(xy, first + (local - 1) % sizes[owner], first + (local + 1) % sizes[owner], owner, offsets, lo, hi)


def cross(ax, ay, bx, by):
    """z of the cross product of vectors a and b, elementwise."""
    return ax * by - ay * bx


def graph_nodes(rings: Rings, obstacles, start: np.ndarray, goal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Node positions ``(M, 2)`` (start, goal, then the convex vertices) and each node's vertex index (-1: none).

    A vertex is convex when the obstacle's angle there is under 180°; after
    the union no obstacle contains another's vertex, but a shared point can
    remain, so vertices strictly inside the obstacles are dropped too.
    """
    a, b = rings.xy[rings.nxt] - rings.xy, rings.xy[rings.prv] - rings.xy  # (V, 2) to next, to previous
    convex = np.flatnonzero(cross(a[:, 0], a[:, 1], b[:, 0], b[:, 1]) > 0)
    convex = convex[~shapely.contains_xy(obstacles, rings.xy[convex, 0], rings.xy[convex, 1])]
    return np.vstack([start, goal, rings.xy[convex]]), np.concatenate([[-1, -1], convex])


def candidate_pairs(rings: Rings, nodes: np.ndarray, vertex_of: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Node pairs ``i < j`` whose segment is tangent at each end that is an obstacle vertex."""
    i, j = np.triu_indices(len(nodes), k=1)
    u = nodes[j] - nodes[i]  # (S, 2)
    keep = np.linalg.norm(u, axis=1) > EPS
    if len(rings.xy) == 0:
        return i[keep], j[keep]
    for end in (i, j):
        v = vertex_of[end]
        is_vertex = v >= 0
        w = np.where(is_vertex, v, 0)
        p, n = rings.xy[rings.prv[w]] - nodes[end], rings.xy[rings.nxt[w]] - nodes[end]  # (S, 2)
        sp, sn = cross(u[:, 0], u[:, 1], p[:, 0], p[:, 1]), cross(u[:, 0], u[:, 1], n[:, 0], n[:, 1])
        scale = np.linalg.norm(u, axis=1) * EPS
        splits = ((sp > scale) & (sn < -scale)) | ((sp < -scale) & (sn > scale))
        keep &= ~(is_vertex & splits)
    return i[keep], j[keep]


def segments_blocked(rings: Rings, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """True for each segment ``a -> b`` ``(S, 2)`` that enters the interior of some obstacle.

    Segments go in chunks; for each, only the rings whose bounding box it
    passes through and whose vertices its line separates are tested vertex
    by vertex (a ring on one closed side of the line cannot be crossed).
    """
    blocked = np.zeros(len(a), dtype=bool)
    if len(rings.xy) == 0:
        return blocked
    step = max(1, CHUNK // len(rings.lo))
    for k in range(0, len(a), step):
        ca, cb = a[k:k + step], b[k:k + step]
        s, o = np.nonzero(slab_overlap(ca, cb, rings.lo, rings.hi))  # (segment, ring) pairs
        s, v = separated_vertices(rings, ca, cb, s, o)
        hit = pair_enters(rings, ca[s], cb[s], v)
        blocked[k + s[hit]] = True
    return blocked


def separated_vertices(rings: Rings, a, b, s: np.ndarray, o: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Expand (segment, ring) pairs to (segment, vertex) pairs, keeping the rings the segment's line cuts."""
    counts = np.diff(rings.offsets)[o]
    if counts.sum() == 0:
        return s, o
    block = np.cumsum(counts) - counts  # (K,) first pair of each (segment, ring)
    s_v = np.repeat(s, counts)
    v = np.repeat(rings.offsets[o] - block, counts) + np.arange(counts.sum())  # (T,)
    u, q = b[s_v] - a[s_v], rings.xy[v] - a[s_v]  # (T, 2)
    side = cross(u[:, 0], u[:, 1], q[:, 0], q[:, 1])
    tol = EPS * np.linalg.norm(u, axis=1)
    cut = np.logical_or.reduceat(side > tol, block) & np.logical_or.reduceat(side < -tol, block)  # (K,)
    keep = np.repeat(cut, counts)
    return s_v[keep], v[keep]


def slab_overlap(a: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """``(S, O)``: the closed segment a -> b meets the box [lo, hi] grown by EPS (slab method)."""
    enter, leave = np.zeros((len(a), len(lo))), np.ones((len(a), len(lo)))
    for axis in (0, 1):
        p, du = a[:, axis, None], (b - a)[:, axis, None]  # (S, 1)
        du = np.where(du == 0, 1e-300, du)  # a fixed coordinate: the slab bounds become ±inf or 0
        with np.errstate(over="ignore"):
            t0, t1 = (lo[None, :, axis] - EPS - p) / du, (hi[None, :, axis] + EPS - p) / du  # (S, O)
        enter = np.maximum(enter, np.minimum(t0, t1))
        leave = np.minimum(leave, np.maximum(t0, t1))
    return enter <= leave


def pair_enters(rings: Rings, a: np.ndarray, b: np.ndarray, v: np.ndarray) -> np.ndarray:
    """For pairs of segment ``a -> b`` ``(T, 2)`` and vertex ``v`` ``(T,)``: does the segment enter the obstacle there?

    Entering happens at a proper crossing of the edge starting at ``v``, at
    ``v`` itself when the segment passes through it into the interior angle,
    or at a segment end lying inside that edge when the segment leaves it
    towards the interior.  With no entry anywhere and both ends outside the
    interior (nodes are), the segment stays outside.
    """
    c, d, p = rings.xy[v], rings.xy[rings.nxt[v]], rings.xy[rings.prv[v]]  # (T, 2)
    u, e = b - a, d - c
    lu, le = np.linalg.norm(u, axis=1), np.linalg.norm(e, axis=1)
    s_c = cross(u[:, 0], u[:, 1], c[:, 0] - a[:, 0], c[:, 1] - a[:, 1])  # c's side of the segment, times |u|
    s_d = cross(u[:, 0], u[:, 1], d[:, 0] - a[:, 0], d[:, 1] - a[:, 1])
    s_a = cross(e[:, 0], e[:, 1], a[:, 0] - c[:, 0], a[:, 1] - c[:, 1])  # a's side of the edge, times |e|
    s_b = cross(e[:, 0], e[:, 1], b[:, 0] - c[:, 0], b[:, 1] - c[:, 1])
    proper = opposite(s_c, s_d, EPS * lu) & opposite(s_a, s_b, EPS * le)
    return proper | through_vertex(a, u, lu, c, d, p, s_c) | end_on_edge(a, b, u, c, e, le, s_a, s_b)


def opposite(s1: np.ndarray, s2: np.ndarray, tol: np.ndarray) -> np.ndarray:
    """Both sides clearly nonzero and of opposite sign."""
    return ((s1 > tol) & (s2 < -tol)) | ((s1 < -tol) & (s2 > tol))


def through_vertex(a, u, lu, c, d, p, s_c) -> np.ndarray:
    """Vertex ``c`` lies on the closed segment and the segment goes from it into the interior angle."""
    t = ((c - a) * u).sum(1) / (lu * lu)  # (T,) position of c along the segment
    on = (np.abs(s_c) <= EPS * lu) & (t >= -EPS / lu) & (t <= 1 + EPS / lu)
    unit = u / lu[:, None]  # (T, 2)
    forward = on & (t < 1 - EPS / lu) & into_angle(unit, d - c, p - c)
    backward = on & (t > EPS / lu) & into_angle(-unit, d - c, p - c)
    return forward | backward


def into_angle(direction: np.ndarray, to_next: np.ndarray, to_prev: np.ndarray) -> np.ndarray:
    """``direction`` ``(T, 2)`` strictly inside the interior angle swept counter-clockwise from ``to_next`` to ``to_prev``."""
    ln, lp = np.linalg.norm(to_next, axis=1), np.linalg.norm(to_prev, axis=1)
    left_of_next = cross(to_next[:, 0], to_next[:, 1], direction[:, 0], direction[:, 1])  # times |to_next|
    right_of_prev = cross(direction[:, 0], direction[:, 1], to_prev[:, 0], to_prev[:, 1])
    convex = cross(to_next[:, 0], to_next[:, 1], to_prev[:, 0], to_prev[:, 1]) > 0
    inside_convex = (left_of_next > EPS * ln) & (right_of_prev > EPS * lp)
    outside_reflex = (left_of_next <= EPS * ln) & (right_of_prev <= EPS * lp)
    return np.where(convex, inside_convex, ~outside_reflex)


def end_on_edge(a, b, u, c, e, le, s_a, s_b) -> np.ndarray:
    """An end of the segment lies inside edge ``c -> c + e`` (not at its vertices) and the segment leaves it inwards."""
    result = np.zeros(len(a), dtype=bool)
    for q, side, sign in ((a, s_a, 1.0), (b, s_b, -1.0)):
        t = ((q - c) * e).sum(1) / (le * le)
        on = (np.abs(side) <= EPS * le) & (t > EPS / le) & (t < 1 - EPS / le)
        inwards = sign * cross(e[:, 0], e[:, 1], u[:, 0], u[:, 1]) > EPS * le * np.linalg.norm(u, axis=1)
        result |= on & inwards
    return result


def dijkstra(count: int, i: np.ndarray, j: np.ndarray, w: np.ndarray) -> np.ndarray | None:
    """Node indices of the shortest path from node 0 to node 1 over undirected edges ``(i, j, w)``; None if apart."""
    src, dst, wt = np.concatenate([i, j]), np.concatenate([j, i]), np.concatenate([w, w])
    order = np.argsort(src, kind="stable")
    src, dst, wt = src[order], dst[order].tolist(), wt[order].tolist()
    first = np.searchsorted(src, np.arange(count + 1)).tolist()
    dist, parent = [math.inf] * count, [-1] * count
    dist[0], heap = 0.0, [(0.0, 0)]
    while heap:
        du, node = heapq.heappop(heap)
        if node == 1:
            break
        if du > dist[node]:
            continue
        for k in range(first[node], first[node + 1]):
            nd = du + wt[k]
            if nd < dist[dst[k]]:
                dist[dst[k]], parent[dst[k]] = nd, node
                heapq.heappush(heap, (nd, dst[k]))
    if math.isinf(dist[1]):
        return None
    path = [1]
    while path[-1] != 0:
        path.append(parent[path[-1]])
    return np.array(path[::-1])
