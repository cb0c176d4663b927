"""The closed loop's judge: did the robot disc touch a wall or a moving obstacle during one frame? Exactly.

Over one frame the robot drives a polyline, each point reached at a known
time (it drives at constant speed, and stands where it waits), and each
moving obstacle translates at constant velocity from where it was to where
it is.  In an obstacle's own frame the robot's motion is then again a
polyline: each of its points less the obstacle's shift at that point's
time.  So the robot touches the obstacle exactly when that relative polyline
comes within the robot radius of the obstacle as it stood at the frame's
start: one exact distance per obstacle, no sampled instants that a thin or
fast obstacle could slip between.  Walls stand still: the driven polyline's
own distance to them.

A collision is also classed: had every mover kept the velocity it had at
the frame's start (the velocity the plan saw), would the robot's frame have
been free?  If so, only a velocity change within the frame (which no
planner can see before its next plan) made it: :func:`free_had_they_coasted`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from shapely.geometry import LineString, Polygon


@dataclass(frozen=True)
class Movers:
    """The moving things at one instant, in m and m/s.

    Polygons with their velocities ``(O, 2)``; discs as centres ``(K, 2)``,
    radii ``(K,)`` and velocities ``(K, 2)``.
    """

    polygons: list
    centres: np.ndarray
    radii: np.ndarray
    velocities: np.ndarray
    disc_velocities: np.ndarray

    @classmethod
    def of(cls, sim) -> "Movers":
        """The movers of a ``DynamicScene`` now (translated copies of checked shapes: no re-check)."""
        obstacles, discs = sim.obstacle_states(), sim.disc_states()
        as_rows = lambda values: np.array(values, dtype=np.float64).reshape(-1, 2)  # noqa: E731
        return cls([np.array(polygon) for _, polygon, _, _ in obstacles],
                   as_rows([c for _, c, _, _, _ in discs]),
                   np.array([r for _, _, r, _, _ in discs], dtype=np.float64),
                   as_rows([v for _, _, v, _ in obstacles]),
                   as_rows([v for _, _, _, v, _ in discs]))

    def coasted(self, dt: float) -> "Movers":
        """Where the movers would be ``dt`` s later at their velocities now (no bounce, no change)."""
        polygons = [p + v * dt for p, v in zip(self.polygons, self.velocities)]
        return Movers(polygons, self.centres + self.disc_velocities * dt, self.radii, self.velocities,
                      self.disc_velocities)


def touches(times: np.ndarray, points: np.ndarray, before: Movers, after: Movers, radius: float, dt: float,
            walls=None) -> bool:
    """Whether the robot disc at ``points`` ``(K, 2)`` at ``times`` ``(K,)`` (0 to ``dt``) touches anything.

    ``before`` and ``after`` are the movers at the frame's start and end,
    in the same order; ``walls`` a map's occupied cells (shapely), or None.
    """
    line = LineString(points) if len(points) > 1 else LineString([points[0], points[0]])
    if walls is not None and line.distance(walls) <= radius:
        return True
    frac = (np.asarray(times, dtype=np.float64) / dt)[:, None]  # (K, 1) share of the frame's motion done
    for a, b in zip(before.polygons, after.polygons):
        shift = b.mean(axis=0) - a.mean(axis=0)  # (2,) the obstacle only translates
        if LineString(points - frac * shift).distance(Polygon(a)) <= radius:
            return True
    if len(before.radii) == 0:
        return False
    relative = points[None] - frac[None] * (after.centres - before.centres)[:, None, :]  # (M, K, 2)
    return bool(np.any(polyline_distance(relative, before.centres) <= before.radii + radius))


def free_had_they_coasted(times: np.ndarray, points: np.ndarray, before: Movers, radius: float, dt: float,
                          walls=None) -> bool:
    """Whether the frame :func:`touches` judged would have been free had every mover kept its velocity of ``before``.

    True for a collision only a velocity change within the frame made (a
    new random velocity; on a map, a step taken back off a wall): the
    plan, made from the frame's start, could not have seen it.
    """
    return not touches(times, points, before, before.coasted(dt), radius, dt, walls)


def polyline_distance(polylines: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Distance ``(M,)`` from each point ``(M, 2)`` to its polyline ``(M, K, 2)``."""
    a, b = polylines[:, :-1], polylines[:, 1:]  # (M, K - 1, 2)
    if a.shape[1] == 0:
        return np.linalg.norm(polylines[:, 0] - points, axis=1)
    ab, ap = b - a, points[:, None, :] - a
    t = np.clip((ab * ap).sum(-1) / np.maximum((ab * ab).sum(-1), 1e-300), 0.0, 1.0)  # (M, K - 1)
    nearest = a + t[..., None] * ab
    return np.linalg.norm(nearest - points[:, None, :], axis=-1).min(axis=1)
