"""A first guess through a building: the shortest route on a coarse copy of the map, as a PI prior.

The swarm seeds a fraction of every group around its prior path (PI).  On a
map, the straight line from start to goal may run through walls and leave
the swarm to find the corridor by chance; a route on the grid starts it in
the right corridor.  The planner asks for one on the first frame, when the
goal jumps, and when the previous path has become blocked; otherwise PI
seeds from the last path, as the paper says.

The coarse grid keeps, per block of ``factor x factor`` cells, the smallest
clearance in it (so a coarse cell is free only if all of it is), and its
16-connected graph of free cells (:data:`MOVES`) is built once per map, radius and factor;
one route is one Dijkstra run in scipy's C code.  The cells near the
scene's other obstacles (``keep_off``: bounding circles of the moving boxes
and walkers) are taken out of the graph for that route, so a path that a
walker blocked is not rerouted through the walker.  For a path that would
meet a mover (the planner's prediction), the circles can also cover where
each mover the robot could meet will be over the horizon (:func:`swept`): a
walker crossing the robot's way is then passed behind, where it no longer
is, instead of in front.

The cell chain is then pulled tight (from each kept point, the farthest
later point in sight: over free coarse cells, or keeping a free coarse
cell's clearance on the map itself, and off the movers' cells), and the
``W`` waypoints keep every corner of the pulled route, the rest going to
its longest legs.  Legs in sight clear the walls, so the prior itself is
free of them; spreading ``W`` points evenly along the unpulled chain
instead cut the corners of about half the warehouse's routes through a
shelf.
"""

from __future__ import annotations

import functools
import math

import numpy as np
from scipy import sparse
from scipy.sparse import csgraph

from .grid_map import GridMap

MAX_COARSE_CELLS = 40_000  # about 200 x 200: a route costs a few milliseconds
MIN_TRACK_STEP = 0.05  # m: the closest that :func:`swept` places a small mover's copies along its track
# The graph's moves, each pair once: a step (rows, columns) and the blocks it crosses on the way, which
# must be free too.  Knight moves besides the 8 neighbours: the route's length is then at most 2.7 %
# above the straight line's in any direction, not 8.2 %, so Dijkstra does not prefer an axis-aligned
# detour round a shelf to the shorter diagonal way round its other end.
MOVES = (((0, 1), ()), ((1, 0), ()), ((1, 1), ()), ((1, -1), ()),
         ((1, 2), ((0, 1), (1, 1))), ((2, 1), ((1, 0), (1, 1))), ((1, -2), ((0, -1), (1, -1))), ((2, -1), ((1, 0), (1, -1))))


def route(grid: GridMap, start, goal, radius: float, waypoints: int, keep_off=None) -> np.ndarray | None:
    """``waypoints`` points ``(W, 2)`` along the grid route from ``start`` to ``goal``; None if there is none.

    ``keep_off`` ``(M, 3)``: circles ``(x, y, reach)`` the route stays
    ``radius`` clear of when it can; when they shut every way (or cover the
    start or goal), the route is planned around the walls alone.
    """
    graph = _graph(grid, float(radius))
    free = graph.free_of(keep_off, radius)
    chain = graph.chain(start, goal, free)
    if chain is None and free is not graph.free:
        free = graph.free
        chain = graph.chain(start, goal, free)
    if chain is None:
        return None
    points = np.concatenate([[start], graph.centres[_turns(chain)], [goal]])  # (K, 2)
    return keep_corners(points[graph.pulled(points, free)], waypoints)


def swept(circles: np.ndarray, seconds: float, origin, speed: float) -> np.ndarray:
    """Circles ``(K, 3)`` ``(x, y, reach)`` over each mover of ``circles`` ``(M, 5)`` and its track for ``seconds``.

    Only the movers that a robot leaving ``origin`` at ``speed`` could meet
    within ``seconds`` (both heading straight for each other) get a track:
    copies of their circle at their velocity, at most a reach apart (so the
    copies overlap and the track has no gap).  The others keep the circle
    of where they are now.
    """
    circles = np.asarray(circles, dtype=np.float64).reshape(-1, 5)
    centre, reach, v = circles[:, :2], circles[:, 2], circles[:, 3:]  # (M, 2), (M,), (M, 2)
    pace = np.linalg.norm(v, axis=1)  # (M,) m/s
    near = np.linalg.norm(centre - np.asarray(origin, dtype=np.float64), axis=1) - reach <= (speed + pace) * seconds
    copies = np.where(near, np.ceil(pace * seconds / np.maximum(reach, MIN_TRACK_STEP)), 0).astype(int) + 1  # (M,)
    mover = np.repeat(np.arange(len(circles)), copies)  # (K,)
    step = np.arange(len(mover)) - np.repeat(np.cumsum(copies) - copies, copies)  # (K,) 0 .. copies - 1
    t = step * seconds / np.maximum(copies[mover] - 1, 1)  # (K,) seconds from now
    return np.column_stack([centre[mover] + v[mover] * t[:, None], reach[mover]])


def _turns(chain: np.ndarray) -> np.ndarray:
    """The cells of ``chain`` ``(K,)`` (row-major indices) where it changes direction: a taut route bends only there."""
    step = np.diff(chain)  # (K - 1,) index step: one value per direction
    return chain[np.flatnonzero(step[1:] != step[:-1]) + 1]


def keep_corners(corners: np.ndarray, count: int) -> np.ndarray:
    """``count`` points ``(count, 2)`` strictly between the ends of polyline ``corners`` ``(K, 2)``, every corner kept.

    The ``count - (K - 2)`` other points go one by one to the leg whose
    pieces are longest, evenly along each: the engine's sampled check
    asks more clearance of a longer segment, so the longest one is what
    matters.  With more corners than points, the points go evenly along
    the polyline instead.
    """
    inner = len(corners) - 2
    seg = np.linalg.norm(np.diff(corners, axis=0), axis=1)  # (K - 1,)
    if inner > count or seg.sum() == 0:
        return _evenly(corners, count)
    per_leg = np.zeros(len(seg), dtype=int)
    for _ in range(count - inner):
        per_leg[np.argmax(seg / (per_leg + 1))] += 1
    points = []
    for leg, n in enumerate(per_leg):
        a, b = corners[leg], corners[leg + 1]
        points += [a + (b - a) * (i + 1) / (n + 1) for i in range(n)]
        if leg < inner:
            points.append(b)
    return np.array(points)


def _samples(a: np.ndarray, ends: np.ndarray, spacing: float) -> np.ndarray:
    """Points ``(J, S, 2)`` along each segment ``a -> ends[j]``, at most ``spacing`` apart, both ends included."""
    steps = int(np.ceil(np.linalg.norm(ends - a, axis=1).max() / spacing)) + 1
    t = np.linspace(0.0, 1.0, steps + 1)[None, :, None]  # (1, S, 1)
    return a + t * (ends - a)[:, None, :]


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
        self.clearance = radius + f * grid.resolution / math.sqrt(2)
        self.free = coarse > self.clearance
        self.shape, self.grid = (hc, wc), grid
        self.size = size = f * grid.resolution
        rows, cols = np.mgrid[0:hc, 0:wc]
        self.centres = np.stack([grid.origin[0] + (cols.ravel() + 0.5) * size,
                                 grid.origin[1] + (rows.ravel() + 0.5) * size], axis=1)  # (Hc·Wc, 2)
        self.edges = self._edges(size)
        self._entry_rows = np.repeat(np.arange(hc * wc), np.diff(self.edges.indptr))  # (nnz,) row of each entry

    def _edges(self, size: float) -> sparse.csr_matrix:
        """Each free pair of :data:`MOVES`, both ways, weighted by its centre distance (``size`` a block's side)."""
        hc, wc = self.shape
        pad = np.zeros((hc + 4, wc + 4), dtype=bool)  # two blocks of nothing round the grid: no bounds checks
        pad[2:-2, 2:-2] = self.free
        rows, cols = np.nonzero(self.free)
        heads, tails, weights = [], [], []
        for (dr, dc), via in MOVES:
            ok = pad[rows + 2 + dr, cols + 2 + dc]
            for vr, vc in via:
                ok &= pad[rows + 2 + vr, cols + 2 + vc]
            heads.append(rows[ok] * wc + cols[ok])
            tails.append((rows[ok] + dr) * wc + cols[ok] + dc)
            weights.append(np.full(ok.sum(), size * math.hypot(dr, dc)))
        n, h, t, w = hc * wc, np.concatenate(heads), np.concatenate(tails), np.concatenate(weights)
        # both directions stored: Dijkstra runs directed, with no symmetrising copy per route
        return sparse.csr_matrix((np.concatenate([w, w]), (np.concatenate([h, t]), np.concatenate([t, h]))), shape=(n, n))

    def free_of(self, keep_off, radius: float) -> np.ndarray:
        """The free coarse cells ``(Hc, Wc)`` less those within ``reach + radius`` of a ``keep_off`` circle."""
        if keep_off is None or len(keep_off) == 0:
            return self.free
        free = self.free.copy()
        hc, wc = self.shape
        x0, y0 = self.grid.origin
        for x, y, reach in np.asarray(keep_off, dtype=np.float64).reshape(-1, 3):
            r = reach + radius + self.size / math.sqrt(2)  # a block's centre within r: some of the block may touch
            c0, c1 = max(0, math.floor((x - r - x0) / self.size)), min(wc, math.ceil((x + r - x0) / self.size))
            r0, r1 = max(0, math.floor((y - r - y0) / self.size)), min(hc, math.ceil((y + r - y0) / self.size))
            if c0 >= c1 or r0 >= r1:
                continue
            cx = x0 + (np.arange(c0, c1) + 0.5) * self.size
            cy = y0 + (np.arange(r0, r1) + 0.5) * self.size
            free[r0:r1, c0:c1] &= (cx[None, :] - x) ** 2 + (cy[:, None] - y) ** 2 > r * r
        return free

    def chain(self, start, goal, free: np.ndarray) -> np.ndarray | None:
        """The coarse cells ``(K,)`` of the shortest route over ``free`` cells, start's first; None if apart."""
        a, b = self.node_of(start, free), self.node_of(goal, free)
        if a is None or b is None:
            return None
        edges = self.edges
        if free is not self.free:  # the kept-off cells' edges weigh infinity: Dijkstra never crosses them
            flat = free.ravel()
            weights = np.where(flat[self._entry_rows] & flat[edges.indices], edges.data, np.inf)
            edges = sparse.csr_matrix((weights, edges.indices, edges.indptr), shape=edges.shape)
        dist, pred = csgraph.dijkstra(edges, indices=a, return_predecessors=True, directed=True)
        if not math.isfinite(dist[b]):
            return None
        cells = [b]
        while cells[-1] != a:
            cells.append(pred[cells[-1]])
        return np.array(cells[::-1])

    def pulled(self, points: np.ndarray, free: np.ndarray) -> list[int]:
        """Indices of ``points`` ``(K, 2)`` that a taut route keeps: from each, the farthest later one in sight."""
        kept_off = None if free is self.free else self.free & ~free  # (Hc, Wc) the cells near the movers
        kept = [0]
        while kept[-1] < len(points) - 1:
            i = kept[-1]
            ahead = np.arange(i + 2, len(points))
            seen = ahead[self.in_sight(points[i], points[ahead], kept_off)]
            kept.append(int(seen[-1]) if len(seen) else i + 1)
        return kept

    def in_sight(self, a: np.ndarray, ends: np.ndarray, kept_off: np.ndarray | None) -> np.ndarray:
        """``(J,)``: segment ``a -> ends[j]`` keeps the route's clearance and stays off the movers' cells.

        Two ways to know, either is enough: samples half a coarse cell apart
        all on free coarse cells (a block's every point has the clearance),
        or samples two map cells apart whose own clearance on the map
        exceeds a free block's plus half the spacing (no staircase: a leg
        may pass a pillar as closely as a block centre would).
        """
        if len(ends) == 0:
            return np.zeros(0, dtype=bool)
        return self._on_free_blocks(a, ends, kept_off) | self._on_clear_cells(a, ends, kept_off)

    def _on_free_blocks(self, a: np.ndarray, ends: np.ndarray, kept_off: np.ndarray | None) -> np.ndarray:
        samples = _samples(a, ends, self.size / 2)  # (J, S, 2)
        row, col, inside = self._cells(samples, self.size, self.shape)
        ok = inside & self.free[row, col]
        if kept_off is not None:
            ok &= ~kept_off[row, col]
        return ok.all(axis=1)

    def _on_clear_cells(self, a: np.ndarray, ends: np.ndarray, kept_off: np.ndarray | None) -> np.ndarray:
        spacing = 2.0 * self.grid.resolution
        samples = _samples(a, ends, spacing)  # (J, S, 2)
        row, col, inside = self._cells(samples, self.grid.resolution, self.grid.shape)
        ok = inside & (self.grid.clearance[row, col] > self.clearance + spacing / 2)
        if kept_off is not None:
            ok &= ~kept_off[row // self.factor, col // self.factor]
        return ok.all(axis=1)

    def _cells(self, samples: np.ndarray, size: float, shape) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Row and column (clipped) of each sample on a grid of ``size`` cells and ``shape``, and whether it is on it."""
        col = np.floor((samples[..., 0] - self.grid.origin[0]) / size).astype(np.int64)
        row = np.floor((samples[..., 1] - self.grid.origin[1]) / size).astype(np.int64)
        inside = (row >= 0) & (row < shape[0]) & (col >= 0) & (col < shape[1])
        return np.clip(row, 0, shape[0] - 1), np.clip(col, 0, shape[1] - 1), inside

    def node_of(self, point, free: np.ndarray) -> int | None:
        """The ``free`` coarse cell of ``point``, or the nearest free one within two cells; None if none."""
        col = math.floor((point[0] - self.grid.origin[0]) / self.size)
        row = math.floor((point[1] - self.grid.origin[1]) / self.size)
        hc, wc = self.shape
        best = None
        for dr in range(-2, 3):
            for dc in range(-2, 3):
                r, c = row + dr, col + dc
                if 0 <= r < hc and 0 <= c < wc and free[r, c]:
                    d = dr * dr + dc * dc
                    if best is None or d < best[0]:
                        best = (d, r * wc + c)
        return None if best is None else best[1]


@functools.lru_cache(maxsize=8)
def _graph(grid: GridMap, radius: float) -> _Graph:
    return _Graph(grid, radius)
