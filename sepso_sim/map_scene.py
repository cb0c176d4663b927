"""Seeded scenarios on a real map: moving boxes and walkers in the free space, start and goal far apart.

Placement uses the map's clearance grid (``GridMap.clearance``): every
obstacle's bounding disc keeps ``gap`` from occupied cells and from the
others, start and goal keep ``keep_free`` from every obstacle and are in one
connected free region wide enough for a robot of ``robot_radius``.  The
shipped ``depot`` and ``warehouse`` scenarios were written by this function
(``make_map_scenario``) and are committed as YAML, as the other shipped
scenes are: numpy does not promise its random streams across versions.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import ndimage

from sepso_planner.engine.grid_map import GridMap
from sepso_planner.engine.scene import Disc, Obstacle

from .scenario import MovingPoint, Scenario
from .map_file import load_map_yaml, occupancy_values, shipped_map

_TRIES = 4000


def make_map_scenario(map_name: str, n_moving: int, seed: int = 0, *, robot_radius: float = 0.2,
                      min_distance: float = 10.0, speed: tuple[float, float] = (0.2, 0.5), gap: float = 0.2,
                      keep_free: float = 1.5, name: str | None = None) -> Scenario:
    """A scenario on shipped map ``map_name`` with ``n_moving`` moving things (half boxes, half walkers)."""
    occupancy = occupancy_values(load_map_yaml(shipped_map(map_name)))
    grid = occupancy.grid_map()
    rng = np.random.default_rng(seed)
    start, goal = _start_goal(rng, grid, robot_radius, min_distance)
    placed: list[tuple[np.ndarray, float]] = [(start, keep_free), (goal, keep_free)]
    obstacles, discs = [], []
    for k in range(n_moving):
        walker = k % 2 == 1
        radius = rng.uniform(0.25, 0.35) if walker else rng.uniform(0.3, 0.5)
        centre = _free_spot(rng, grid, radius + gap, placed)
        placed.append((centre, radius + gap))
        heading, v = rng.uniform(0, 2 * math.pi), rng.uniform(*speed)
        velocity = (round(v * math.cos(heading), 3), round(v * math.sin(heading), 3))
        if walker:
            discs.append(Disc(f"walker_{k}", tuple(np.round(centre, 3)), round(radius, 3), velocity))
        else:
            corners = np.array([(-1, -1), (1, -1), (1, 1), (-1, 1)]) * radius / math.sqrt(2)
            turn = rng.uniform(0, math.pi / 2)
            c, s = math.cos(turn), math.sin(turn)
            polygon = np.round(centre + corners @ np.array([[c, s], [-s, c]]), 3)
            obstacles.append(Obstacle(f"box_{k}", tuple(map(tuple, polygon)), velocity))
    bounds = grid.bounds
    return Scenario(name=name or map_name, map=bounds, search_bounds=bounds, obstacle_limits=bounds,
                    start=MovingPoint(_rounded(start)), goal=MovingPoint(_rounded(goal)),
                    obstacles=tuple(obstacles), frame_dt=0.1, discs=tuple(discs), occupancy_map=map_name,
                    occupancy=occupancy)


def _start_goal(rng, grid: GridMap, robot_radius: float, min_distance: float) -> tuple[np.ndarray, np.ndarray]:
    """Two free points at least ``min_distance`` apart in the largest region a robot of ``robot_radius`` can drive."""
    regions, count = ndimage.label(grid.clearance > robot_radius + 0.3)
    if count == 0:
        raise ValueError("make_map_scenario: no free region wide enough for the robot")
    largest = np.argmax(np.bincount(regions.ravel())[1:]) + 1
    rows, cols = np.nonzero(regions == largest)
    for _ in range(_TRIES):
        a, b = rng.integers(len(rows), size=2)
        start, goal = (grid.centre_of(rows[i], cols[i]) for i in (a, b))
        if np.linalg.norm(goal - start) >= min_distance:
            return start, goal
    raise ValueError(f"make_map_scenario: no free start and goal {min_distance} m apart")


def _free_spot(rng, grid: GridMap, reach: float, placed) -> np.ndarray:
    """A cell centre whose clearance exceeds ``reach`` and which keeps off everything ``placed``."""
    rows, cols = np.nonzero(grid.clearance > reach)
    for _ in range(_TRIES):
        i = rng.integers(len(rows))
        spot = grid.centre_of(rows[i], cols[i])
        if all(np.linalg.norm(spot - p) > r + reach for p, r in placed):
            return spot
    raise ValueError("make_map_scenario: no room left for another obstacle")


def _rounded(point: np.ndarray) -> tuple[float, float]:
    return tuple(round(float(v), 3) for v in point)

