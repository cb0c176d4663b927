"""Moving-obstacle prediction: where a robot driving the path meets obstacles that keep their velocities.

The kernel is checked against a brute-force space-time simulation (shapely,
dense time samples), then the planner is checked to dodge an obstacle that
would cross its straight path exactly when the robot gets there.
"""

import numpy as np
import pytest
import torch
from shapely.geometry import Point, Polygon

from sepso_planner.engine import hyperparams
from sepso_planner.engine.config import PlannerConfig
from sepso_planner.engine.geometry import contact_count_lanes, predicted_contact_count_lanes, to_lanes
from sepso_planner.engine.planner import Planner
from sepso_planner.engine.scene import Bounds, Obstacle, Scene

BOUNDS = Bounds(0.0, 0.0, 4.0, 4.0)
BOX = [(1.8, 2.9), (2.2, 2.9), (2.2, 3.3), (1.8, 3.3)]
SPEED = 0.3


def predicted(path, obstacles, radius=0.0, speed=SPEED, horizon=60.0, spread=0.0, near=0.0):
    """Q_p of one path ``(P, 2)`` among ``obstacles``."""
    t = Scene(tuple(obstacles), BOUNDS, radius).to_tensors(16, "cpu", torch.float64, moving_only=True)
    px, py = to_lanes(torch.tensor(np.asarray([path]), dtype=torch.float64))
    return float(predicted_contact_count_lanes(px, py, t.edges, t.edge_v, radius, speed,
                                               horizon, spread, near)[0])


def counted_now(path, obstacles, radius=0.0):
    """The static contact count ``Q`` of one path ``(P, 2)`` against ``obstacles`` as they are now."""
    scene = Scene(tuple(obstacles), BOUNDS).to_tensors(16, "cpu", torch.float64)
    px, py = to_lanes(torch.tensor(np.asarray([path]), dtype=torch.float64))
    return float(contact_count_lanes(px, py, scene.edges, radius)[0])


def simulated_distance(path, obstacle, speed=SPEED, horizon=60.0, samples=4000, spread=0.0):
    """Closest approach, less ``spread·t``, of a robot driving ``path`` at ``speed`` to ``obstacle`` moving on
    until ``horizon`` and standing there after it."""
    path = np.asarray(path, dtype=np.float64)
    seg = np.linalg.norm(np.diff(path, axis=0), axis=1)
    ends = np.concatenate([[0.0], np.cumsum(seg)])
    times = np.linspace(0.0, ends[-1] / speed, samples)
    poly, v = np.asarray(obstacle.polygon), np.asarray(obstacle.velocity)
    xs, ys = np.interp(times * speed, ends, path[:, 0]), np.interp(times * speed, ends, path[:, 1])
    moved = np.minimum(times, horizon)
    return min(Point(x, y).distance(Polygon(poly + v * t)) - spread * t for x, y, t in zip(xs, ys, moved))


def test_obstacle_arriving_when_the_robot_does_is_a_contact():
    falling = Obstacle("box", BOX, velocity=(0.0, -0.2))  # covers y = 2 around t = 5 s, when the robot is at x = 2
    assert predicted([(0.5, 2.0), (3.5, 2.0)], [falling]) > 0


def test_obstacle_that_has_passed_before_the_robot_arrives_is_no_contact():
    fast = Obstacle("box", BOX, velocity=(0.0, -1.0))  # through y = 2 by t = 1.3 s; the robot is at x = 2 at 5 s
    assert predicted([(0.5, 2.0), (3.5, 2.0)], [fast]) == 0


def test_an_obstacle_is_not_followed_past_the_horizon():
    falling = Obstacle("box", BOX, velocity=(0.0, -0.2))  # would cover y = 2 from 4.5 s; at 3 s it is at y 2.3-2.7
    assert predicted([(0.5, 2.0), (2.0, 2.0), (3.5, 2.0)], [falling], horizon=3.0) == 0


def test_after_the_horizon_an_obstacle_stands_where_it_was_then():
    """A path reaching a mover's horizon position later meets it there: waiting past the horizon gains nothing."""
    falling = Obstacle("box", BOX, velocity=(0.0, -0.2))  # at 3 s: y 2.3-2.7; gone below y = 2.5 by 4.3 s
    path = [(0.5, 2.5), (1.4, 2.5), (3.5, 2.5)]  # at x = 1.4 at 3 s, at x 1.8-2.2 from 4.3 s to 5.7 s
    assert predicted(path, [falling], horizon=60.0) == 0  # followed on, it has passed when the robot comes
    assert predicted(path, [falling], horizon=3.0) > 0  # stopped at 3 s, it stands on the path


def test_an_imminent_contact_counts_twice_and_a_later_one_once():
    """With ``near``, the segments that start before it count double: one imminent meeting weighs as two."""
    crossing = Obstacle("box", [(0.7, 2.1), (0.9, 2.1), (0.9, 2.3), (0.7, 2.3)], velocity=(0.0, -0.2))  # at 1 s
    falling = Obstacle("box", BOX, velocity=(0.0, -0.2))  # at x = 2 when the robot is, 5 s on
    path = [(0.5, 2.0), (1.0, 2.0), (2.0, 2.0), (3.5, 2.0)]  # segments start at 0, 1.67 and 5 s
    soon, late = predicted(path, [crossing]), predicted(path, [falling])
    assert soon > 0 and late > 0
    assert predicted(path, [crossing], near=1.5) == 2 * soon
    assert predicted(path, [falling], near=1.5) == late


def test_static_obstacles_are_left_to_the_static_count():
    wall = Obstacle("wall", [(1.9, 1.0), (2.1, 1.0), (2.1, 3.0), (1.9, 3.0)])
    assert predicted([(0.5, 2.0), (3.5, 2.0)], [wall]) == 0


def test_a_still_moving_obstacle_counts_as_the_static_count_at_time_zero():
    crawling = Obstacle("box", BOX, velocity=(1e-9, 0.0))
    path = [(1.0, 3.1), (3.0, 3.1)]
    now = counted_now(path, [crawling])
    assert now > 0 and predicted(path, [crawling]) == now


def with_horizon_point(path, horizon, speed=SPEED):
    """``path`` ``(P, 2)`` with a point where the robot is at ``horizon`` (the count is exact on segments that the
    horizon does not cut, see ``predicted_contact_count_lanes``)."""
    ends = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))]) / speed
    k = int(np.searchsorted(ends, horizon))
    if k == 0 or k >= len(path):
        return path
    at = path[k - 1] + (path[k] - path[k - 1]) * (horizon - ends[k - 1]) / (ends[k] - ends[k - 1])
    return np.vstack([path[:k], at, path[k:]])


def test_spread_keeps_the_robot_further_from_obstacles_that_may_turn():
    falling = Obstacle("box", BOX, velocity=(0.0, -0.1))  # 0.4 m above the path when the robot passes at 5 s
    path = [(0.5, 2.0), (3.5, 2.0)]
    assert predicted(path, [falling], radius=0.1) == 0
    assert predicted(path, [falling], radius=0.1, spread=0.1) > 0


@pytest.mark.parametrize("seed, spread, horizon", [(s, 0.0, 60.0) for s in range(4)] + [(4, 0.0, 3.0), (5, 0.0, 6.0)]
                         + [(s, 0.05, 60.0) for s in range(6, 8)] + [(8, 0.05, 4.0)])
def test_agrees_with_a_space_time_simulation(seed, spread, horizon):
    rng = np.random.default_rng(seed)
    radius, margin = 0.1, 0.02
    checked = 0
    for _ in range(40):
        path = rng.uniform(0.3, 3.7, size=(4, 2))
        centre, v = rng.uniform(1.0, 3.0, 2), rng.uniform(-0.3, 0.3, 2)
        box = Obstacle("box", [tuple(centre + d) for d in ((-0.2, -0.2), (0.2, -0.2), (0.2, 0.2), (-0.2, 0.2))],
                       velocity=tuple(v))
        if Point(*path[0]).distance(Polygon(box.polygon)) <= radius:
            continue
        gap = simulated_distance(path, box, horizon=horizon, spread=spread) - radius
        if abs(gap) < margin:  # too close to call with time samples
            continue
        hit = predicted(with_horizon_point(path, horizon), [box], radius, horizon=horizon, spread=spread) > 0
        # Exact for fixed clearance; with spread a segment takes its later end's clearance, so it may only over-count.
        assert hit == (gap < 0) if spread == 0 else hit or gap > 0, (path.tolist(), box)
        checked += 1
    assert checked >= 20


def dodging_scene():
    return Scene((Obstacle("box", BOX, velocity=(0.0, -0.2)),), BOUNDS, 0.05)


def planner(horizon: float) -> Planner:
    cfg = PlannerConfig(groups=8, particles=40, compile=False, seed=3, prediction_horizon_s=horizon,
                        robot_speed=SPEED)
    return Planner(cfg, hyperparams.load(hyperparams.shipped("paper_sepso_path")))


def test_without_prediction_the_plan_runs_into_the_arriving_obstacle():
    result = planner(0.0).plan(dodging_scene(), (0.5, 2.0), (3.5, 2.0))
    assert result.collision_free and result.predicted_contacts == 0  # not computed without prediction
    assert simulated_distance(result.waypoints, dodging_scene().obstacles[0]) < 0.05


def test_with_prediction_the_plan_dodges_the_arriving_obstacle():
    result = planner(20.0).plan(dodging_scene(), (0.5, 2.0), (3.5, 2.0))
    assert result.ok and result.collision_free and result.predicted_contacts == 0
    assert simulated_distance(result.waypoints, dodging_scene().obstacles[0]) > 0.05
    assert result.fitness == pytest.approx(result.length)


def test_prediction_settings_are_validated():
    with pytest.raises(ValueError, match="prediction_horizon_s"):
        PlannerConfig(prediction_horizon_s=-1.0)
    with pytest.raises(ValueError, match="robot_speed"):
        PlannerConfig(robot_speed=0.0)
    with pytest.raises(ValueError, match="prediction_weight"):
        PlannerConfig(prediction_weight=float("nan"))


def test_zero_horizon_counts_the_movers_as_they_are_now():
    falling = Obstacle("box", BOX, velocity=(0.0, -0.2))
    path = [(0.5, 2.0), (2.0, 3.1), (3.5, 2.0)]  # through the box as it is now, clear of where it goes
    now = counted_now(path, [falling])
    assert now > 0 and predicted(path, [falling], horizon=0.0) == now and predicted(path, [falling]) == 0
