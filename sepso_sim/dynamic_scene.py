"""The moving scene: obstacles translate and bounce, start and goal slide and bounce.

Motion rules (the paper's, Fig. PP): every frame each moving obstacle
translates by ``velocity·dt``; a velocity component flips when any vertex has
left the obstacle limits on that axis (a disc's rim, for a disc).  With
``velocity_change_rate`` > 0 each moving obstacle and disc also draws, at that mean rate per second, a new random
velocity (uniform direction, speed up to the scenario's fastest obstacle):
the "random velocity changes" motion mode, seeded.  Start and goal move by
``velocity·dt``; a coordinate that leaves the search bounds is clamped back to
the bound and its velocity component flips.  Stepping the shipped ``paper``
scenario with ``dt = 1 s`` reproduces the authors' first 100 frames.

On a scenario with an occupancy map, moving things also bounce off the
occupied cells and off each other: a step that would bring an obstacle's
bounding disc (centroid, farthest vertex; a disc is its own) closer to an
occupied cell than its radius, or into another moving thing's bounding disc,
is taken back and that thing's velocity reversed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sepso_planner.engine.scene import Bounds, Disc, Obstacle, Scene

from .scenario import Scenario

# A vertex exactly on a limit has not left it: without this margin, float
# round-off of metre values would bounce where the centimetre original does not.
_LIMIT_MARGIN = 1e-9


@dataclass
class _Point:
    p: np.ndarray  # (2,)
    v: np.ndarray  # (2,)


class DynamicScene:
    """Mutable state of a scenario, advanced by :meth:`step`."""

    def __init__(self, scenario: Scenario, velocity_change_rate: float = 0.0, seed: int = 0):
        if not velocity_change_rate >= 0.0:
            raise ValueError(f"velocity_change_rate must be >= 0, got {velocity_change_rate!r}")
        self.scenario = scenario
        self.velocity_change_rate = float(velocity_change_rate)
        self._rng = np.random.default_rng(seed)
        self.time = 0.0
        self.frame = 0
        self._ids = [o.id for o in scenario.obstacles]
        self._static = np.array([o.static for o in scenario.obstacles], dtype=bool)
        self._polygons = [np.array(o.polygon, dtype=np.float64) for o in scenario.obstacles]
        self._velocity = np.array([o.velocity for o in scenario.obstacles], dtype=np.float64).reshape(-1, 2)
        discs = scenario.discs
        self._disc_centre = np.array([d.center for d in discs], dtype=np.float64).reshape(-1, 2)  # (K, 2)
        self._disc_radius = np.array([d.radius for d in discs], dtype=np.float64)  # (K,)
        self._disc_velocity = np.array([d.velocity for d in discs], dtype=np.float64).reshape(-1, 2)  # (K, 2)
        self._disc_static = np.array([d.static for d in discs], dtype=bool)
        speeds = np.linalg.norm(np.concatenate([self._velocity, self._disc_velocity]), axis=1)
        self._max_speed = float(speeds.max(initial=0.0))
        self._grid = scenario.grid  # GridMap or None
        self.start = _Point(np.array(scenario.start.position), np.array(scenario.start.velocity))
        self.goal = _Point(np.array(scenario.goal.position), np.array(scenario.goal.velocity))

    def step(self, dt: float | None = None) -> None:
        """Advance the scene by ``dt`` seconds (default: the scenario's frame_dt)."""
        dt = self.scenario.frame_dt if dt is None else float(dt)
        lim = self.scenario.obstacle_limits
        before = self._grid is not None and ([p.copy() for p in self._polygons], self._disc_centre.copy())
        if self.velocity_change_rate > 0.0:
            self._change_velocities(dt)
        lo = np.array([lim.xmin, lim.ymin]) - _LIMIT_MARGIN
        hi = np.array([lim.xmax, lim.ymax]) + _LIMIT_MARGIN
        for i, poly in enumerate(self._polygons):
            if self._static[i]:
                continue
            poly += self._velocity[i] * dt
            left = ((poly < lo) | (poly > hi)).any(axis=0)  # (2,) per axis
            self._velocity[i, left] *= -1
        self._step_discs(dt, lo, hi)
        if self._grid is not None:
            self._bounce_off_the_map(before)
        for point in (self.start, self.goal):
            _slide(point, dt, self.scenario.search_bounds)
        self.time += dt
        self.frame += 1

    def _bounding_discs(self) -> tuple[np.ndarray, np.ndarray]:
        """Centres ``(O + K, 2)`` and radii ``(O + K,)`` of every obstacle's bounding disc, then every disc."""
        centres = [poly.mean(axis=0) for poly in self._polygons]
        radii = [np.linalg.norm(poly - c, axis=1).max() for poly, c in zip(self._polygons, centres)]
        return (np.concatenate([np.reshape(centres, (-1, 2)), self._disc_centre]),
                np.concatenate([radii, self._disc_radius]))

    def _bounce_off_the_map(self, before) -> None:
        """Take back the step of every moving thing that now touches occupied cells or another's disc."""
        centres, radii = self._bounding_discs()
        moving = ~np.concatenate([self._static, self._disc_static])
        cells = [self._grid.cell_of(x, y) for x, y in centres]
        blocked = np.array([c is None or self._grid.clearance[c] < r for c, r in zip(cells, radii)], dtype=bool)
        gap = np.linalg.norm(centres[:, None] - centres[None], axis=-1) - (radii[:, None] + radii[None])  # (T, T)
        np.fill_diagonal(gap, np.inf)
        crowded = (gap < 0).any(axis=1)
        undo = moving & (blocked | crowded)
        polygons, disc_centres = before
        n = len(self._polygons)
        for i in np.flatnonzero(undo[:n]):
            self._polygons[i] = polygons[i]
            self._velocity[i] *= -1
        back = undo[n:]
        self._disc_centre[back] = disc_centres[back]
        self._disc_velocity[back] *= -1

    def _step_discs(self, dt: float, lo: np.ndarray, hi: np.ndarray) -> None:
        """Move every moving disc; a velocity component flips when its rim has left the limits on that axis."""
        moving = ~self._disc_static[:, None]  # (K, 1)
        self._disc_centre += np.where(moving, self._disc_velocity * dt, 0.0)
        r = self._disc_radius[:, None]
        left = ((self._disc_centre - r < lo) | (self._disc_centre + r > hi)) & moving  # (K, 2)
        self._disc_velocity[left] *= -1

    def _change_velocities(self, dt: float) -> None:
        """Give each moving obstacle (then each moving disc), with probability ``1 - exp(-rate·dt)``, a new random velocity."""
        for static, velocity in ((self._static, self._velocity), (self._disc_static, self._disc_velocity)):
            change = ~static & (self._rng.random(len(static)) < -np.expm1(-self.velocity_change_rate * dt))
            angle = self._rng.uniform(0.0, 2.0 * np.pi, change.sum())
            speed = self._rng.uniform(0.0, self._max_speed, change.sum())
            velocity[change] = np.stack([np.cos(angle), np.sin(angle)], axis=1) * speed[:, None]

    def obstacles(self) -> tuple[Obstacle, ...]:
        """The obstacles at the current time."""
        return tuple(Obstacle(*state) for state in self.obstacle_states())

    def obstacle_states(self) -> tuple[tuple[str, tuple[tuple[float, float], ...], tuple[float, float], bool], ...]:
        """The obstacles at the current time as plain ``(id, polygon, velocity, static)`` values, not re-checked.

        Motion only translates the scenario's checked polygons, so their shapes
        stay valid.  For callers that check them anyway (the sim node's message
        encoder does), this skips ``Obstacle``'s checks, which cost more than
        the rest of a frame's stepping.
        """
        return tuple(
            (oid, tuple(map(tuple, poly.tolist())), tuple(vel.tolist()), bool(st))
            for oid, poly, vel, st in zip(self._ids, self._polygons, self._velocity, self._static)
        )

    def discs(self) -> tuple[Disc, ...]:
        """The discs at the current time."""
        return tuple(Disc(*state) for state in self.disc_states())

    def disc_states(self) -> tuple[tuple[str, tuple[float, float], float, tuple[float, float], bool], ...]:
        """The discs at the current time as plain ``(id, center, radius, velocity, static)`` values."""
        return tuple(
            (d.id, tuple(c.tolist()), d.radius, tuple(v.tolist()), d.static)
            for d, c, v in zip(self.scenario.discs, self._disc_centre, self._disc_velocity)
        )

    def planning_scene(self, robot_radius: float = 0.0) -> Scene:
        """The current obstacles and discs, and the scenario's map if it has one, as an engine ``Scene``."""
        return Scene(self.obstacles(), self.scenario.search_bounds, robot_radius, self.discs(), self._grid)

    def start_goal(self) -> tuple[tuple[float, float], tuple[float, float]]:
        return tuple(self.start.p), tuple(self.goal.p)


def _slide(point: _Point, dt: float, bounds: Bounds) -> None:
    """Move a point by ``v·dt``, clamping and reflecting at ``bounds``."""
    point.p = point.p + point.v * dt
    for axis, (lo, hi) in enumerate(((bounds.xmin, bounds.xmax), (bounds.ymin, bounds.ymax))):
        if point.p[axis] > hi:
            point.p[axis] = hi
            point.v[axis] *= -1
        elif point.p[axis] < lo:
            point.p[axis] = lo
            point.v[axis] *= -1
