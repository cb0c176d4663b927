"""Seeded random scenarios: non-overlapping convex and L/U-shaped obstacles, and walking discs, on a square map.

Each obstacle is drawn inside a bounding disc; discs keep ``gap`` apart from
each other, ``clearance`` from the start and goal, and stay inside the map, so
at frame 0 no two obstacles overlap, start and goal are free and every moving
obstacle is inside the obstacle limits (the map).  Coordinates are rounded to
millimetres and velocities to 0.1 mm/s, so a scenario written with
``scenario.to_yaml`` reads back identically.  The same arguments give the same
scenario (numpy's ``default_rng``; discs are drawn after the polygons, so
adding them leaves the polygons of a seed as they were; numpy does not promise its streams across
versions, which is why shipped scenes are committed as YAML).
"""

from __future__ import annotations

import math

import numpy as np

from sepso_planner.engine.scene import Bounds, Disc, Obstacle

from .scenario import MovingPoint, Scenario

_CANDIDATES = 512  # centres tried at once for one obstacle
_ROUNDS = 20  # batches of candidates before giving up


def random_scenario(
    seed: int,
    n_moving: int = 8,
    n_static: int = 4,
    size_m: float = 4.0,
    max_speed: float = 0.1,
    *,
    coverage: float = 0.15,
    nonconvex_share: float = 0.3,
    frame_dt: float = 1.0,
    name: str | None = None,
    n_discs: int = 0,
    disc_radius: float = 0.25,
) -> Scenario:
    """A random scenario on a ``size_m`` square map, start near (0, 0) and goal near the far corner.

    ``coverage`` is the share of the map covered by the obstacles' bounding
    discs (it sets their mean radius); ``nonconvex_share`` of the obstacles are
    L or U shapes, the rest convex.  Moving obstacles go at 25 % to 100 % of
    ``max_speed`` (m/s) in a random direction; static ones stand still.
    ``n_discs`` walkers (discs of ``disc_radius`` m, as a people tracker
    reports them) go at the same speeds, placed by the same rules.
    Raises ``ValueError`` for bad arguments or when the discs do not fit.
    """
    _check_arguments(n_moving, n_static, size_m, max_speed, coverage, nonconvex_share)
    if n_discs < 0 or not (math.isfinite(disc_radius) and disc_radius > 0):
        raise ValueError(f"random_scenario: need n_discs >= 0 and disc_radius > 0, got {n_discs}, {disc_radius}")
    rng = np.random.default_rng(seed)
    count = n_moving + n_static
    mean_radius = math.sqrt(coverage * size_m**2 / (math.pi * max(count, 1)))
    start, goal = np.full(2, round(0.1 * size_m, 3)), np.full(2, round(0.9 * size_m, 3))
    radii = rng.uniform(0.7, 1.3, count) * mean_radius  # (O,)
    keep = dict(keep_free=(start, goal), clearance=mean_radius, gap=0.25 * mean_radius)
    centres = _place_discs(rng, radii, size_m, **keep)
    obstacles = []
    for i, (centre, radius) in enumerate(zip(centres, radii)):
        moving = i < n_moving
        shape = _shape(rng, nonconvex=rng.random() < nonconvex_share)  # (k, 2) in the unit disc
        polygon = np.round(centre + radius * _rotate(shape, rng.uniform(0, 2 * math.pi)), 3)
        velocity = _velocity(rng, max_speed) if moving else (0.0, 0.0)
        obstacles.append(Obstacle(f"{'dyn' if moving else 'sta'}_{i}", tuple(map(tuple, polygon)), velocity, not moving))
    walkers = np.full(n_discs, float(disc_radius))
    walker_centres = _place_discs(rng, np.concatenate([radii, walkers]), size_m, **keep, placed=centres)[count:]
    discs = tuple(Disc(f"walker_{k}", tuple(np.round(c, 3)), disc_radius, _velocity(rng, max_speed))
                  for k, c in enumerate(walker_centres))
    world = Bounds(0.0, 0.0, float(size_m), float(size_m))
    return Scenario(
        name=name or f"random_{seed}",
        map=world,
        search_bounds=world,
        obstacle_limits=world,
        start=MovingPoint(tuple(map(float, start))),
        goal=MovingPoint(tuple(map(float, goal))),
        obstacles=tuple(obstacles),
        frame_dt=frame_dt,
        discs=discs,
    )


def _check_arguments(n_moving, n_static, size_m, max_speed, coverage, nonconvex_share) -> None:
    if min(n_moving, n_static) < 0:
        raise ValueError(f"random_scenario: obstacle counts must be >= 0, got {n_moving} moving, {n_static} static")
    if not (math.isfinite(size_m) and size_m > 0):
        raise ValueError(f"random_scenario: size_m must be > 0, got {size_m}")
    if not (math.isfinite(max_speed) and max_speed >= 0):
        raise ValueError(f"random_scenario: max_speed must be >= 0, got {max_speed}")
    if not 0 < coverage <= 0.5:
        raise ValueError(f"random_scenario: coverage must be in (0, 0.5], got {coverage}")
    if not 0 <= nonconvex_share <= 1:
        raise ValueError(f"random_scenario: nonconvex_share must be in [0, 1], got {nonconvex_share}")


def _place_discs(rng, radii: np.ndarray, size: float, keep_free, clearance: float, gap: float,
                 placed: np.ndarray | None = None) -> np.ndarray:
    """Centres ``(O, 2)`` of discs of ``radii`` inside the map, ``gap`` apart and ``clearance`` off ``keep_free``.

    The first ``len(placed)`` discs are already at ``placed``; the rest are drawn.
    """
    free = np.array(keep_free)  # (F, 2)
    centres = np.zeros((0, 2)) if placed is None else placed
    for i, r in enumerate(radii[len(centres):], start=len(centres)):
        lo, hi = r + gap / 2, size - r - gap / 2
        for _ in range(_ROUNDS):
            c = rng.uniform(lo, hi, (_CANDIDATES, 2))  # (C, 2)
            ok = (np.linalg.norm(c[:, None] - free[None], axis=-1) >= r + clearance).all(axis=1)
            if len(centres):
                ok &= (np.linalg.norm(c[:, None] - centres[None], axis=-1) >= r + radii[:i] + gap).all(axis=1)
            if ok.any():
                break
        else:
            raise ValueError(f"random_scenario: no room for obstacle {i} of {len(radii)}; lower coverage or the count")
        centres = np.vstack([centres, c[ok.argmax()]])
    return centres


def _shape(rng, nonconvex: bool) -> np.ndarray:
    """A simple polygon ``(k, 2)`` inside the unit disc: an L or U, or a convex 3- to 8-gon."""
    if nonconvex:
        t = rng.uniform(0.25, 0.4)  # half the arm thickness, in the [-1, 1] square
        a = -1 + 2 * t
        if rng.random() < 0.5:  # L
            outline = [(-1, -1), (1, -1), (1, a), (a, a), (a, 1), (-1, 1)]
        else:  # U, open towards +y
            b = 1 - 2 * t
            outline = [(-1, -1), (1, -1), (1, 1), (b, 1), (b, a), (-b, a), (-b, 1), (-1, 1)]
        return np.array(outline) / math.sqrt(2)
    k = int(rng.integers(3, 9))
    angles = (np.arange(k) + rng.uniform(-0.25, 0.25, k)) * 2 * math.pi / k  # increasing: convex on an ellipse
    return np.stack([np.cos(angles), rng.uniform(0.5, 1.0) * np.sin(angles)], axis=1)


def _rotate(points: np.ndarray, angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return points @ np.array([[c, s], [-s, c]])


def _velocity(rng, max_speed: float) -> tuple[float, float]:
    speed, heading = rng.uniform(0.25, 1.0) * max_speed, rng.uniform(0, 2 * math.pi)
    return round(speed * math.cos(heading), 4), round(speed * math.sin(heading), 4)
