"""The reference of the map benchmarks' lengths: a lower bound of the shortest path on a map snapshot.

The optimum on a map is the shortest path that keeps ``radius`` from every
occupied cell (exact squares) and from the moving polygons and discs of the
frame.  Its obstacles are the cells and the movers grown by ``radius``.  The
grown cells' staircases have about 3,600-3,900 vertices on the shipped
maps, and the query time grows with the square of the convex ones, so the
walls are grown by ``radius - tol`` and then simplified by ``tol`` (Douglas-Peucker
moves no boundary point by more than ``tol``).  Every shape here lies
inside its true grown shape: shapely's round buffers are inscribed in
their circles, and the simplified walls stay within ``radius`` of a cell.
A path around smaller obstacles is no longer, so the reference is a lower
bound of the optimum: a length ratio against it can only be pessimistic.
With ``tol`` = 5 mm it lies within 0.1 % of the optimum on the shipped
maps' start and goal (against a 2 mm tolerance), and within 1.5 cm on a
short path around one wall.

The segment test is shapely's, against the obstacles shrunk by 1 µm
(touching and running along a boundary stay allowed; shrinking lowers the
bound again): this module's own exact test takes tens of seconds per
query on a map's few thousand vertices, shapely's prepared geometry a
fraction of one.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import shapely
from shapely.geometry import Point, Polygon

from sepso_planner.demo.shapely_check import occupied_cells

from benchlib.visibility_graph import ShortestPath, shortest_around

SHRINK = 1e-6  # metres the segment test's obstacles are shrunk by


class MapReference:
    """Lower-bound shortest paths on one map for a robot of ``radius``, walls built once."""

    def __init__(self, grid, radius: float, tol: float = 0.005):
        if not 0.0 <= tol < radius:
            raise ValueError(f"tol must be in [0, radius), got {tol} for radius {radius}")
        self.radius = radius
        self.walls = occupied_cells(grid).buffer(radius - tol, quad_segs=8).simplify(tol)

    def shortest(self, start, goal, polygons: Sequence = (), discs: Sequence = ()) -> ShortestPath | None:
        """The lower bound from ``start`` to ``goal`` around the walls, ``polygons`` and ``discs`` ``(centre, radius)``."""
        movers = [Polygon(p).buffer(self.radius, quad_segs=8) for p in polygons]
        movers += [Point(*centre).buffer(r + self.radius, quad_segs=8) for centre, r in discs]
        obstacles = shapely.union_all([self.walls, *movers])
        shapely.prepare(obstacles)
        core = obstacles.buffer(-SHRINK)
        shapely.prepare(core)

        def blocked(_rings, a: np.ndarray, b: np.ndarray) -> np.ndarray:
            return shapely.intersects(core, shapely.linestrings(np.stack([a, b], axis=1)))

        return shortest_around(obstacles, start, goal, blocked)
