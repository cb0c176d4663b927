"""Snapshot planners as closed-loop peers: the exact visibility graph, plain and on swept obstacles.

``vg`` plans the exact shortest path around this instant's obstacles (grown
by the robot radius), replanned every frame like SEPSO.  ``vg_swept`` is
the usual cheap way to make a snapshot planner time-aware: each moving
obstacle is replaced by the convex hull of where it is and where it will be
after the horizon at its current velocity, except one whose sweep covers
the start or the goal (it would shut the robot in), which stays as it is.
Discs become 32-gons drawn round them.  Both answer as the engine does (a
``PlanResult``), so the closed loop drives them and recovers with them
exactly as with SEPSO.
"""

from __future__ import annotations

import time

import numpy as np
from shapely.geometry import MultiPoint, Point, Polygon

from sepso_planner.engine.scene import Scene
from sepso_planner.engine.status import PlanResult, PlanStatus, StopReason

from benchlib.visibility_graph import disc_outline, shortest_path

class GraphPeer:
    """The visibility graph as a planner: ``horizon`` 0 plans on the snapshot, > 0 on swept obstacles."""

    def __init__(self, horizon: float = 0.0):
        self.horizon = horizon

    def reset(self, seed: int | None = None) -> None:
        """Nothing to forget: every plan is from scratch."""

    def plan(self, scene: Scene, start, goal) -> PlanResult:
        t0 = time.perf_counter()
        start, goal = np.asarray(start, dtype=np.float64), np.asarray(goal, dtype=np.float64)
        now = self.obstacles(scene)
        for status, point in ((PlanStatus.START_IN_COLLISION, start), (PlanStatus.GOAL_IN_COLLISION, goal)):
            if any(Point(*point).distance(Polygon(p)) < scene.robot_radius for p, _ in now):
                return PlanResult(status, elapsed_s=time.perf_counter() - t0)
        polygons = [self.swept(p, v, scene.robot_radius, start, goal) for p, v in now]
        best = shortest_path(polygons, start, goal, scene.robot_radius, scene.bounds)
        if best is None:
            return PlanResult(PlanStatus.NO_COLLISION_FREE_PATH, message="no path in the visibility graph",
                              elapsed_s=time.perf_counter() - t0)
        return PlanResult(PlanStatus.OK, waypoints=best.waypoints, length=best.length, fitness=best.length,
                          iterations=1, collision_free=True, stop_reason=StopReason.NOT_RUN,
                          elapsed_s=time.perf_counter() - t0)

    @staticmethod
    def obstacles(scene: Scene) -> list[tuple[np.ndarray, np.ndarray]]:
        """Every polygon and disc (as a polygon) ``(V, 2)`` with its velocity ``(2,)``."""
        shapes = [(np.asarray(o.polygon, dtype=np.float64), np.asarray(o.velocity)) for o in scene.obstacles]
        return shapes + [(np.asarray(disc_outline(d.center, d.radius).exterior.coords[:-1]), np.asarray(d.velocity))
                         for d in scene.discs]

    def swept(self, polygon: np.ndarray, velocity: np.ndarray, radius: float, start, goal) -> np.ndarray:
        """``polygon`` swept over the horizon (convex hull), unless the sweep would cover the start or goal."""
        if self.horizon <= 0 or not np.any(velocity):
            return polygon
        hull = MultiPoint(np.concatenate([polygon, polygon + self.horizon * velocity])).convex_hull
        if any(Point(*p).distance(hull) < radius for p in (start, goal)):
            return polygon
        return np.asarray(hull.exterior.coords[:-1])
