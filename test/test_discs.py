"""Disc obstacles (people, as trackers report them): exact in the contact count, in prediction and in plans.

A disc is one zero-length row whose reach is its radius; these tests hold the
kernel to the exact distance (shapely) and the planner to keeping clear of it.
"""

import numpy as np
import pytest
import torch
from shapely.geometry import LineString, Point

from sepso_planner.engine import geometry, hyperparams
from sepso_planner.engine.config import PlannerConfig
from sepso_planner.engine.planner import Planner
from sepso_planner.engine.scene import Bounds, Disc, Obstacle, Scene

BOUNDS = Bounds(0.0, 0.0, 4.0, 4.0)
BOX = [(2.5, 0.5), (3.0, 0.5), (3.0, 1.0), (2.5, 1.0)]


def counts(paths, discs, radius=0.0, obstacles=(), capacity=16, dtype=torch.float64):
    """Contact counts ``(B,)`` of paths ``(B, P, 2)`` in a scene of ``discs`` (and polygon ``obstacles``)."""
    scene = Scene(tuple(obstacles), BOUNDS, radius, tuple(discs))
    edges = scene.to_tensors(capacity, "cpu", dtype).edges
    return geometry.contact_count(torch.tensor(np.asarray(paths), dtype=dtype), edges, radius)


def test_a_disc_is_one_row_at_its_centre_reaching_its_radius():
    scene = Scene((Obstacle("box", BOX),), BOUNDS, 0.0, (Disc("person", (1.0, 2.0), 0.3, (0.2, 0.0)),))
    assert scene.num_edges == 5
    t = scene.to_tensors(8, "cpu", torch.float64)
    assert t.edges.c[4].tolist() == t.edges.d[4].tolist() == [1.0, 2.0]
    assert t.edges.reach.tolist() == [0.0] * 4 + [0.3] + [0.0] * 3
    assert t.edge_v[4].tolist() == [0.2, 0.0]
    assert scene.to_tensors(8, "cpu", moving_only=True).num_edges == 1  # the box stands still


@pytest.mark.parametrize("radius", [0.0, 0.1])
def test_the_disc_count_agrees_with_the_exact_distance(radius):
    rng = np.random.default_rng(0)
    discs = [Disc(f"p{i}", rng.uniform(0.5, 3.5, 2), rng.uniform(0.1, 0.5)) for i in range(4)]
    paths = rng.uniform(0.0, 4.0, size=(400, 3, 2))
    got = counts(paths, discs, radius).numpy() > 0
    gaps = np.array([min(LineString(p).distance(Point(d.center)) - d.radius for d in discs) for p in paths]) - radius
    clear = np.abs(gaps) > 1e-6  # exactly touching is contact by the tolerance; leave the knife edge out
    assert clear.sum() > 380 and (got[clear] == (gaps[clear] < 0)).all()
    assert 0 < got.sum() < len(paths)  # both outcomes were tested


def test_a_segment_passing_the_centre_between_its_ends_is_a_contact():
    person = Disc("person", (2.0, 2.0), 0.2)
    assert counts([[(1.0, 2.1), (3.0, 2.1)]], [person])[0] > 0  # both ends 1 m away, the middle 0.1 m
    assert counts([[(1.0, 2.3), (3.0, 2.3)]], [person])[0] == 0
    assert counts([[(1.0, 2.3), (3.0, 2.3)]], [person], radius=0.15)[0] > 0


def test_a_path_wholly_inside_a_disc_is_a_contact():
    assert counts([[(2.0, 2.0), (2.05, 2.0), (2.1, 2.0)]], [Disc("crowd", (2.0, 2.0), 0.5)])[0] > 0


def test_points_inside_a_disc_are_in_collision():
    edges = Scene((), BOUNDS, 0.0, (Disc("person", (2.0, 2.0), 0.3),)).to_tensors(4, "cpu").edges
    points = torch.tensor([[2.0, 2.0], [2.25, 2.0], [2.35, 2.0]])
    assert geometry.points_in_collision(points, edges, 0.0).tolist() == [True, True, False]
    assert geometry.points_in_collision(points, edges, 0.1).tolist() == [True, True, True]


def test_discs_do_not_take_part_in_the_polygon_winding():
    """A point next to a disc but inside no polygon is not counted as inside something."""
    edges = Scene((Obstacle("box", BOX),), BOUNDS, 0.0, (Disc("person", (1.0, 1.0), 0.2),)).to_tensors(8, "cpu").edges
    points = torch.tensor([[1.0, 1.5], [2.75, 0.75], [1.5, 1.0]])
    assert geometry.points_in_collision(points, edges, 0.0).tolist() == [False, True, False]


def predicted(path, disc, radius=0.0, speed=0.3, horizon=60.0):
    scene = Scene((), BOUNDS, radius, (disc,))
    t = scene.to_tensors(4, "cpu", torch.float64, moving_only=True)
    px, py = geometry.to_lanes(torch.tensor(np.asarray([path]), dtype=torch.float64))
    return float(geometry.predicted_contact_count_lanes(px, py, t.edges, t.edge_v, radius, speed, horizon)[0])


def test_a_walker_arriving_when_the_robot_does_is_a_predicted_contact():
    walker = Disc("walker", (2.0, 3.0), 0.2, (0.0, -0.2))  # reaches y = 2 at t = 5 s, when the robot is at x = 2
    assert predicted([(0.5, 2.0), (3.5, 2.0)], walker) > 0
    assert predicted([(0.5, 2.0), (3.5, 2.0)], Disc("runner", (2.0, 3.0), 0.2, (0.0, -1.0))) == 0  # gone by then


def test_moving_disc_prediction_agrees_with_a_space_time_simulation():
    rng = np.random.default_rng(1)
    speed, radius, checked = 0.3, 0.1, 0
    for _ in range(60):
        path = rng.uniform(0.3, 3.7, size=(4, 2))
        disc = Disc("d", rng.uniform(1.0, 3.0, 2), rng.uniform(0.1, 0.3), rng.uniform(-0.3, 0.3, 2))
        ends = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))])
        times = np.linspace(0.0, ends[-1] / speed, 4000)
        robot = np.stack([np.interp(times * speed, ends, path[:, k]) for k in (0, 1)], axis=1)  # (T, 2)
        centre = np.asarray(disc.center) + times[:, None] * np.asarray(disc.velocity)
        gap = (np.linalg.norm(robot - centre, axis=1) - disc.radius).min() - radius
        if abs(gap) < 0.01 or gap + radius < 0 and np.linalg.norm(path[0] - disc.center) < disc.radius + radius:
            continue  # too close to call with time samples, or a start inside the disc
        assert (predicted(path, disc, radius, speed) > 0) == (gap < 0), (path.tolist(), disc)
        checked += 1
    assert checked >= 30


def disc_planner(horizon=0.0, seed=5):
    cfg = PlannerConfig(groups=8, particles=40, compile=False, seed=seed, prediction_horizon_s=horizon, robot_speed=0.3)
    return Planner(cfg, hyperparams.load(hyperparams.shipped("paper_sepso_path")))


def test_the_planner_keeps_the_robot_radius_clear_of_a_crowd_of_discs():
    rng = np.random.default_rng(2)
    crowd = tuple(Disc(f"person_{i}", rng.uniform(1.0, 3.0, 2), 0.2, rng.uniform(-0.1, 0.1, 2)) for i in range(6))
    scene = Scene((Obstacle("box", BOX),), BOUNDS, 0.1, crowd)
    result = disc_planner().plan(scene, (0.3, 0.3), (3.7, 3.7))
    assert result.ok and result.collision_free
    line = LineString(result.waypoints)
    assert min(line.distance(Point(d.center)) - d.radius for d in crowd) > scene.robot_radius


def test_with_prediction_the_plan_dodges_an_arriving_walker():
    walker = Disc("walker", (2.0, 3.0), 0.2, (0.0, -0.2))
    scene = Scene((), BOUNDS, 0.05, (walker,))
    assert predicted([(0.5, 2.0), (3.5, 2.0)], walker, 0.05) > 0  # the straight line meets it
    result = disc_planner(horizon=20.0).plan(scene, (0.5, 2.0), (3.5, 2.0))
    assert result.ok and result.predicted_contacts == 0
    assert predicted(result.waypoints, walker, 0.05) == 0


def test_moved_moves_the_discs_at_their_velocities():
    scene = Scene((), BOUNDS, 0.0, (Disc("walker", (1.0, 1.0), 0.2, (0.5, -0.25)),))
    assert scene.moved(2.0).discs[0].center == (2.0, 0.5)
    assert scene.discs[0].center == (1.0, 1.0)


@pytest.mark.parametrize("kwargs, reason", [
    ({"radius": 0.0}, "radius must be > 0"),
    ({"radius": -0.1}, "radius must be > 0"),
    ({"radius": float("nan")}, "non-finite"),
    ({"center": (float("inf"), 0.0)}, "non-finite"),
    ({"center": (2e5, 0.0)}, "beyond"),
    ({"velocity": (0.1, 0.0), "static": True}, "static disc must have velocity"),
    ({"center": (1.0, 2.0, 3.0)}, "pairs"),
])
def test_unusable_discs_are_refused_with_the_reason(kwargs, reason):
    fields = {"id": "p", "center": (1.0, 1.0), "radius": 0.2, **kwargs}
    with pytest.raises(ValueError, match=reason):
        Disc(**fields)


def test_ids_are_unique_across_polygons_and_discs():
    with pytest.raises(ValueError, match="duplicate obstacle ids"):
        Scene((Obstacle("a", BOX),), BOUNDS, 0.0, (Disc("a", (1.0, 1.0), 0.2),))
