"""The sampling peer: OMPL's RRT* in the plane under a time budget, then OMPL's path simplifier.

States live in a 2-D ``RealVectorStateSpace`` over the scene bounds; a state
is valid when it does not touch the obstacles (inflated by the robot radius),
and a motion when its segment does not: both tested exactly on one shapely
prepared geometry (the motion by a custom ``MotionValidator``, one segment
test per motion, instead of OMPL's default of checking states along it).
On a map, the walls (its occupied cells grown by the robot radius) are one
more prepared geometry, built once per peer, not per frame.  Building the
space and the problem is set-up; only the solve and the simplification are
timed (``SamplingPlan.solve_s``).  The reported path is the one after
``PathSimplifier.simplifyMax``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import shapely
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou
from shapely.geometry import Polygon

from sepso_planner.engine.scene import Scene

from benchlib.visibility_graph import CIRCUMSCRIBED, ROUND_SEGMENTS, disc_outline

@dataclass(frozen=True)
class SamplingPlan:
    """RRT*'s answer: waypoints ``(P, 2)`` after simplification, or None when it found no exact solution."""

    waypoints: np.ndarray | None
    solve_s: float = 0.0  # seconds in solve and simplify, the set-up excluded


class SegmentValidator(ob.MotionValidator):
    """A motion is valid when its segment touches none of ``shapes`` (prepared shapely geometries)."""

    def __init__(self, si, shapes):
        super().__init__(si)
        self.shapes = shapes

    def checkMotion(self, s1, s2, *last_valid):
        line = shapely.linestrings([[s1[0], s1[1]], [s2[0], s2[1]]])
        return not any(shapely.intersects(shape, line) for shape in self.shapes)


def obstacle_geometry(scene: Scene):
    """One prepared shapely geometry of all obstacles (discs as polygons round them), grown by the robot radius.

    The round parts are polygons drawn round their circles, so a path clear
    of them clears the true shapes.
    """
    shapes = [Polygon(o.polygon) for o in scene.obstacles]
    shapes += [disc_outline(d.center, d.radius) for d in scene.discs]
    union = shapely.union_all(shapes)
    if scene.robot_radius > 0:
        union = union.buffer(scene.robot_radius * CIRCUMSCRIBED, quad_segs=ROUND_SEGMENTS)  # never inside the true ones
    shapely.prepare(union)
    return union


class SamplingPeer:
    """RRT* with a fixed time budget per plan (a fresh tree every frame)."""

    def __init__(self, budget_s: float, seed: int = 0, walls=None):
        """``walls``: a map's occupied cells as one shapely geometry, already grown by the robot radius."""
        ou.setLogLevel(ou.LOG_NONE)
        ou.RNG.setSeed(seed + 1)  # OMPL reserves 0; only a call before its first sampler takes effect
        self.budget_s = budget_s
        self.walls = walls
        if walls is not None:
            shapely.prepare(walls)

    def plan(self, scene: Scene, start, goal) -> SamplingPlan:
        """Plan ``start`` to ``goal`` through ``scene`` within the budget, then simplify."""
        shapes = [obstacle_geometry(scene)] + ([self.walls] if self.walls is not None else [])
        space = ob.RealVectorStateSpace(2)
        bounds = ob.RealVectorBounds(2)
        b = scene.bounds
        for axis, (low, high) in enumerate(((b.xmin, b.xmax), (b.ymin, b.ymax))):
            bounds.setLow(axis, low)
            bounds.setHigh(axis, high)
        space.setBounds(bounds)
        si = ob.SpaceInformation(space)
        si.setStateValidityChecker(lambda s: not any(shapely.intersects_xy(shape, s[0], s[1]) for shape in shapes))
        validator = SegmentValidator(si, shapes)
        si.setMotionValidator(validator)
        si.setup()
        pdef = ob.ProblemDefinition(si)
        pdef.setStartAndGoalStates(self._state(si, start), self._state(si, goal))
        pdef.setOptimizationObjective(ob.PathLengthOptimizationObjective(si))
        planner = og.RRTstar(si)
        planner.setProblemDefinition(pdef)
        planner.setup()
        t0 = time.perf_counter()
        planner.solve(self.budget_s)
        if not pdef.hasExactSolution():
            return SamplingPlan(None, time.perf_counter() - t0)
        path = pdef.getSolutionPath()
        og.PathSimplifier(si).simplifyMax(path)
        waypoints = np.array([[path.getState(i)[0], path.getState(i)[1]] for i in range(path.getStateCount())])
        return SamplingPlan(waypoints, time.perf_counter() - t0)

    @staticmethod
    def _state(si, xy):
        state = si.allocState()
        state[0], state[1] = float(xy[0]), float(xy[1])
        return state
