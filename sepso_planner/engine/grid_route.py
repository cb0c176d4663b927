"""A first guess through a building: the shortest route on a coarse copy of the map, as a PI prior.

The swarm seeds a fraction of every group around its prior path (PI).  On a
map, the straight line from start to goal may run through walls and leave
the swarm to find the corridor by chance; a route on the grid starts it in
the right corridor.  The planner asks for one on the first frame, when the
goal jumps, and when the previous path has become blocked; otherwise PI
seeds from the last path, as the paper says.

The coarse grid keeps, per block of ``factor x factor`` cells, the smallest
clearance in it (so a coarse cell is free only if all of it is), and its
8-connected graph of free cells is built once per map, radius and factor;
one route is one Dijkstra run in scipy's C code.
"""

from __future__ import annotations

import functools
import math

import numpy as np
from scipy import sparse
from scipy.sparse import csgraph

from .grid_map import GridMap

MAX_COARSE_CELLS = 40_000  # about 200 x 200: a route costs a few milliseconds


def route(grid: GridMap, start, goal, radius: float, waypoints: int) -> np.ndarray | None:
    """``waypoints`` points ``(W, 2)`` evenly along the grid route from ``start`` to ``goal``; None if there is none."""
    graph = _graph(grid, float(radius))
    a, b = graph.node_of(start), graph.node_of(goal)
    if a is None or b is None:
        return None
    dist, pred = csgraph.dijkstra(graph.edges, indices=a, return_predecessors=True, directed=False)
    if not math.isfinite(dist[b]):
        return None
    chain = [b]
    while chain[-1] != a:
        chain.append(pred[chain[-1]])
    points = np.concatenate([[start], graph.centres[chain[::-1]][1:-1], [goal]])  # (K, 2)
    return _evenly(points, waypoints)


def _evenly(points: np.ndarray, count: int) -> np.ndarray:
    """``count`` points ``(count, 2)`` at equal arc length strictly between the ends of polyline ``points``."""
    seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
    along = np.concatenate([[0.0], np.cumsum(seg)])
    at = along[-1] * np.arange(1, count + 1) / (count + 1)
    return np.stack([np.interp(at, along, points[:, 0]), np.interp(at, along, points[:, 1])], axis=1)


class _Graph:
    """The free coarse cells of a map as an undirected weighted graph (8-connected, edge = centre distance)."""

    def __init__(self, grid: GridMap, radius: float):
        h, w = grid.shape
        self.factor = max(1, math.ceil(math.sqrt(h * w / MAX_COARSE_CELLS)))
        f = self.factor
        hc, wc = -(-h // f), -(-w // f)
        padded = np.zeros((hc * f, wc * f), dtype=np.float32)
        padded[:h, :w] = grid.clearance
        coarse = padded.reshape(hc, f, wc, f).min(axis=(1, 3))  # (Hc, Wc) the least clearance in each block
        # A block's centre is within f·res/√2 of every point in it: the route needs that much more clearance.
        self.free = coarse > radius + f * grid.resolution / math.sqrt(2)
        self.shape, self.grid = (hc, wc), grid
        rows, cols = np.mgrid[0:hc, 0:wc]
        size = f * grid.resolution
        self.centres = np.stack([grid.origin[0] + (cols.ravel() + 0.5) * size,
                                 grid.origin[1] + (rows.ravel() + 0.5) * size], axis=1)  # (Hc·Wc, 2)
        self.edges = self._edges(size)

    def _edges(self, size: float) -> sparse.csr_matrix:
        hc, wc = self.shape
        index = np.arange(hc * wc).reshape(hc, wc)
        heads, tails, weights = [], [], []
        for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):  # each neighbour pair once: (r, c) and (r + dr, c + dc)
            lo, hi = max(0, -dc), wc - max(0, dc)  # the columns c whose neighbour c + dc is on the grid
            a, b = index[:hc - dr, lo:hi], index[dr:, lo + dc:hi + dc]
            both = self.free.ravel()[a.ravel()] & self.free.ravel()[b.ravel()]
            heads.append(a.ravel()[both])
            tails.append(b.ravel()[both])
            weights.append(np.full(both.sum(), size * math.hypot(dr, dc)))
        n = hc * wc
        return sparse.csr_matrix((np.concatenate(weights), (np.concatenate(heads), np.concatenate(tails))), shape=(n, n))

    def node_of(self, point) -> int | None:
        """The free coarse cell of ``point``, or the nearest free one within two cells; None if none."""
        size = self.factor * self.grid.resolution
        col = math.floor((point[0] - self.grid.origin[0]) / size)
        row = math.floor((point[1] - self.grid.origin[1]) / size)
        hc, wc = self.shape
        best = None
        for dr in range(-2, 3):
            for dc in range(-2, 3):
                r, c = row + dr, col + dc
                if 0 <= r < hc and 0 <= c < wc and self.free[r, c]:
                    d = dr * dr + dc * dc
                    if best is None or d < best[0]:
                        best = (d, r * wc + c)
        return None if best is None else best[1]


@functools.lru_cache(maxsize=8)
def _graph(grid: GridMap, radius: float) -> _Graph:
    return _Graph(grid, radius)
