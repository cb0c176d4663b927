"""The sampling peer: OMPL's RRT* in the plane under a time budget, then OMPL's path simplifier.

States live in a 2-D ``RealVectorStateSpace`` over the scene bounds; a state
is valid when it does not touch the obstacles (inflated by the robot radius),
tested on one shapely prepared geometry.  OMPL validates motions by checking
states every ``resolution`` of the space's maximum extent, ten times finer
than its default 1 %; a motion can still clip a corner thinner than that,
which the benchmark's independent check then counts as a collision.
On a map, the walls (its occupied cells grown by the robot radius) are one
more prepared geometry, built once per peer, not per frame.
The reported path is the one after ``PathSimplifier.simplifyMax``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou
from shapely.geometry import Point, Polygon

from sepso_planner.engine.scene import Scene

RESOLUTION = 0.001  # motion-check step, fraction of the state space's maximum extent


@dataclass(frozen=True)
class SamplingPlan:
    """RRT*'s answer: waypoints ``(P, 2)`` after simplification, or None when it found no exact solution."""

    waypoints: np.ndarray | None


def obstacle_geometry(scene: Scene):
    """One prepared shapely geometry of all obstacles (discs as polygons around them), grown by the robot radius."""
    shapes = [Polygon(o.polygon) for o in scene.obstacles]
    shapes += [Point(*d.center).buffer(d.radius / math.cos(math.pi / 32)) for d in scene.discs]  # circumscribed: 32 sides
    union = shapely.union_all(shapes)
    if scene.robot_radius > 0:
        union = union.buffer(scene.robot_radius)
    shapely.prepare(union)
    return union


class SamplingPeer:
    """RRT* with a fixed time budget per plan (a fresh tree every frame)."""

    def __init__(self, budget_s: float, seed: int = 0, resolution: float = RESOLUTION, walls=None):
        """``walls``: a map's occupied cells as one shapely geometry, already grown by the robot radius."""
        ou.setLogLevel(ou.LOG_NONE)
        ou.RNG.setSeed(seed + 1)  # OMPL reserves 0; only a call before its first sampler takes effect
        self.budget_s = budget_s
        self.resolution = resolution
        self.walls = walls
        if walls is not None:
            shapely.prepare(walls)

    def plan(self, scene: Scene, start, goal) -> SamplingPlan:
        """Plan ``start`` to ``goal`` through ``scene`` within the budget, then simplify."""
        obstacles = obstacle_geometry(scene)
        space = ob.RealVectorStateSpace(2)
        bounds = ob.RealVectorBounds(2)
        b = scene.bounds
        for axis, (low, high) in enumerate(((b.xmin, b.xmax), (b.ymin, b.ymax))):
            bounds.setLow(axis, low)
            bounds.setHigh(axis, high)
        space.setBounds(bounds)
        si = ob.SpaceInformation(space)
        walls = self.walls
        if walls is None:
            si.setStateValidityChecker(lambda s: not shapely.intersects_xy(obstacles, s[0], s[1]))
        else:
            si.setStateValidityChecker(lambda s: not (shapely.intersects_xy(obstacles, s[0], s[1])
                                                      or shapely.intersects_xy(walls, s[0], s[1])))
        si.setStateValidityCheckingResolution(self.resolution)
        si.setup()
        pdef = ob.ProblemDefinition(si)
        pdef.setStartAndGoalStates(self._state(si, start), self._state(si, goal))
        pdef.setOptimizationObjective(ob.PathLengthOptimizationObjective(si))
        planner = og.RRTstar(si)
        planner.setProblemDefinition(pdef)
        planner.setup()
        planner.solve(self.budget_s)
        if not pdef.hasExactSolution():
            return SamplingPlan(None)
        path = pdef.getSolutionPath()
        og.PathSimplifier(si).simplifyMax(path)
        return SamplingPlan(np.array([[path.getState(i)[0], path.getState(i)[1]] for i in range(path.getStateCount())]))

    @staticmethod
    def _state(si, xy):
        state = si.allocState()
        state[0], state[1] = float(xy[0]), float(xy[1])
        return state
