"""The contact count decides what the planner calls collision-free.

Hand-drawn cases first (one expectation per test), then random paths checked
against shapely and against a brute-force crossing count.
"""

import math

import numpy as np
import pytest
import torch
from shapely.geometry import LineString, Point, Polygon

from sepso_planner.engine import geometry
from sepso_planner.engine.scene import Bounds, Obstacle, Scene

BOUNDS = Bounds(-5.0, -5.0, 5.0, 5.0)
SQUARE = [(1.0, 1.0), (2.0, 1.0), (2.0, 2.0), (1.0, 2.0)]
L_SHAPE = [(0.0, 0.0), (3.0, 0.0), (3.0, 1.0), (1.0, 1.0), (1.0, 3.0), (0.0, 3.0)]  # notch: x, y in (1, 3]
U_SHAPE = [(0.0, 0.0), (3.0, 0.0), (3.0, 3.0), (2.0, 3.0), (2.0, 1.0), (1.0, 1.0), (1.0, 3.0), (0.0, 3.0)]
ROOT2 = math.sqrt(2.0)


def make_scene(polygons, radius=0.0):
    return Scene(tuple(Obstacle(f"obs{i}", p) for i, p in enumerate(polygons)), BOUNDS, radius)


def contacts(paths, polygons, radius=0.0, capacity=None):
    """Contact counts ``(B,)`` of paths ``(B, P, 2)`` among ``polygons``."""
    scene = make_scene(polygons, radius)
    tensors = scene.to_tensors(capacity or max(scene.num_edges, 1), "cpu")
    return geometry.contact_count(torch.tensor(paths, dtype=torch.float32), tensors.edges, radius)


def collides(path, *polygons, radius=0.0) -> bool:
    return bool(contacts([path], polygons, radius)[0] > 0)


def shift(polygon, dx, dy):
    return [(x + dx, y + dy) for x, y in polygon]


# -- hand-drawn cases ------------------------------------------------------


def test_straight_path_without_obstacles_is_free():
    assert contacts([[(-4.0, -4.0), (4.0, 4.0)]], [], capacity=16).tolist() == [0.0]


def test_path_across_a_square_collides_and_counts_both_crossings():
    assert contacts([[(0.0, 1.5), (3.0, 1.5)]], [SQUARE]).tolist() == [2.0]


def test_path_passing_beside_a_square_is_free():
    assert not collides([(0.0, 2.5), (3.0, 2.5)], SQUARE)


def test_path_across_an_arm_of_an_L_collides():
    assert collides([(2.0, -1.0), (2.0, 2.0)], L_SHAPE)


def test_path_into_the_notch_of_an_L_is_free():
    # A bounding box of the L would cover this path; the L itself does not.
    assert not collides([(1.5, 3.5), (1.5, 1.5), (3.5, 1.5)], L_SHAPE)


def test_path_into_the_opening_of_a_U_without_touching_is_free():
    assert not collides([(1.5, 4.0), (1.5, 1.2), (1.8, 4.0)], U_SHAPE)


def test_path_across_the_base_of_a_U_collides():
    assert collides([(1.5, 4.0), (1.5, -1.0)], U_SHAPE)


def test_segment_wholly_inside_an_obstacle_collides():
    big = [(0.0, 0.0), (4.0, 0.0), (4.0, 4.0), (0.0, 4.0)]
    assert collides([(1.0, 1.0), (3.0, 3.0)], big)
    assert collides([(1.0, 1.0), (3.0, 1.0), (2.0, 3.0)], big)


def test_path_exactly_through_a_vertex_collides():
    # x + y = 2 touches the square only at its corner (1, 1).
    assert collides([(0.0, 2.0), (2.0, 0.0)], SQUARE)


def test_path_along_an_edge_collides():
    assert collides([(0.0, 1.0), (3.0, 1.0)], SQUARE)


def test_waypoint_on_an_edge_collides():
    assert collides([(0.0, 0.0), (1.5, 1.0), (3.0, 0.0)], SQUARE)


@pytest.mark.parametrize("radius, expected", [(0.0, False), (0.04, False), (0.06, True)])
def test_path_five_centimetres_from_an_edge_collides_only_with_a_larger_robot(radius, expected):
    assert collides([(0.0, 0.95), (3.0, 0.95)], SQUARE, radius=radius) == expected


def _diagonal_past_corner(gap):
    """A path running diagonally past the square's corner (1, 1) at distance ``gap``."""
    c = 2.0 - gap * ROOT2  # the line x + y = c
    return [(c + 1.0, -1.0), (-1.0, c + 1.0)]


@pytest.mark.parametrize("radius, expected", [(0.0, False), (0.04, False), (0.06, True)])
def test_path_five_centimetres_from_a_corner_collides_only_with_a_larger_robot(radius, expected):
    assert collides(_diagonal_past_corner(0.05), SQUARE, radius=radius) == expected


def test_inflation_is_round_at_corners():
    # A box grown by 0.06 would reach 0.06·√2 ≈ 0.085 towards this path; a round corner does not.
    assert not collides(_diagonal_past_corner(0.07), SQUARE, radius=0.06)


def random_paths(rng, count, points=4, low=-5.0, high=5.0):
    return rng.uniform(low, high, size=(count, points, 2))


@pytest.mark.parametrize("radius", [0.0, 0.3])
def test_clockwise_and_counter_clockwise_polygons_give_the_same_counts(radius):
    paths = random_paths(np.random.default_rng(1), 200).tolist()
    polygons = [shift(L_SHAPE, -4, -4), shift(U_SHAPE, 1, 1), SQUARE]
    reversed_polygons = [p[::-1] for p in polygons]
    assert torch.equal(contacts(paths, polygons, radius), contacts(paths, reversed_polygons, radius))


def test_padded_edges_change_nothing():
    paths = random_paths(np.random.default_rng(2), 200).tolist()
    polygons = [shift(L_SHAPE, -4, -4), shift(U_SHAPE, 1, 1)]
    exact = contacts(paths, polygons, 0.2, capacity=14)
    padded = contacts(paths, polygons, 0.2, capacity=1024)
    assert torch.equal(exact, padded)
    # Padding sits at the bounds' corner; a path through that corner is still free.
    assert contacts([[(-5.0, -5.0), (-5.0, 5.0)]], polygons, 0.2, capacity=1024).tolist() == [0.0]


# -- random paths against independent references ---------------------------

MIXED = [
    shift(L_SHAPE, -4.5, -4.5),  # non-convex
    shift(U_SHAPE, 1.0, 1.0),  # non-convex
    [(-3.0, 1.0), (-1.0, 1.5), (-2.0, 3.5)],  # convex triangle
    shift(SQUARE, 0.0, -4.0),  # convex square
    [(2.0, -1.0), (4.0, -3.0), (4.5, -0.5), (3.5, -1.5)],  # non-convex arrow head
]


def test_random_paths_agree_with_shapely():
    rng = np.random.default_rng(7)
    shapes = [Polygon(p) for p in MIXED]
    agreed, outcomes = 0, set()
    for radius in [0.0, *rng.uniform(0.0, 0.5, size=15)]:
        paths = random_paths(rng, 40)
        counts = contacts(paths.tolist(), MIXED, float(radius))
        for path, count in zip(paths, counts.tolist()):
            line = LineString(path)
            distance = min(line.distance(s) for s in shapes)
            if abs(distance - radius) < 1e-4:  # a float32 tie; skip it
                continue
            expected = any(line.intersects(s) for s in shapes) if radius == 0 else distance <= radius
            assert (count > 0) == expected, (path.tolist(), radius, distance, count)
            agreed += 1
            outcomes.add(expected)
    assert agreed >= 600 and outcomes == {True, False}


def _orient(a, b, c):
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])


def brute_force_crossings(path, polygons):
    """Pairs (path segment, polygon edge) whose interiors cross, in float64."""
    total = 0
    for a, b in zip(path[:-1], path[1:]):
        for poly in polygons:
            for c, d in zip(poly, poly[1:] + poly[:1]):
                if _orient(a, b, c) * _orient(a, b, d) < 0 and _orient(c, d, a) * _orient(c, d, b) < 0:
                    total += 1
    return total


def _general_position(path, shapes, vertices, margin=1e-3):
    """No path point inside or near an obstacle, and no obstacle vertex near the path."""
    line = LineString(path)
    points = [Point(p) for p in path]
    return all(s.distance(p) > margin for s in shapes for p in points) and all(
        line.distance(v) > margin for v in vertices
    )


def test_with_zero_radius_the_count_is_the_number_of_crossings():
    rng = np.random.default_rng(11)
    shapes = [Polygon(p) for p in MIXED]
    vertices = [Point(v) for p in MIXED for v in p]
    paths = random_paths(rng, 800, points=5)
    counts = contacts(paths.tolist(), MIXED, 0.0).tolist()
    checked = []
    for path, count in zip(paths.tolist(), counts):
        if _general_position(path, shapes, vertices):
            expected = brute_force_crossings(path, MIXED)
            assert count == expected, (path, count, expected)
            checked.append(expected)
    assert len(checked) >= 300 and max(checked) >= 4 and 0 in checked


# -- points ------------------------------------------------------------------


@pytest.mark.parametrize(
    "point, radius, expected",
    [
        ((1.5, 1.5), 0.0, True),  # inside
        ((4.0, 4.0), 0.0, False),  # far outside
        ((4.0, 4.0), 0.5, False),
        ((0.95, 1.5), 0.04, False),  # 5 cm from the left edge
        ((0.95, 1.5), 0.06, True),
        ((1.0 - 0.05 / ROOT2, 1.0 - 0.05 / ROOT2), 0.04, False),  # 5 cm from the corner
        ((1.0 - 0.05 / ROOT2, 1.0 - 0.05 / ROOT2), 0.06, True),
    ],
)
def test_points_in_collision(point, radius, expected):
    tensors = make_scene([SQUARE], radius).to_tensors(16, "cpu")
    hit = geometry.points_in_collision(torch.tensor([point], dtype=torch.float32), tensors.edges, radius)
    assert hit.tolist() == [expected]


def test_points_in_collision_checks_each_point():
    tensors = make_scene([SQUARE, shift(SQUARE, 2.0, 0.0)]).to_tensors(16, "cpu")
    points = torch.tensor([(1.5, 1.5), (2.5, 1.5), (3.5, 1.5), (0.0, 0.0)])
    assert geometry.points_in_collision(points, tensors.edges, 0.0).tolist() == [True, False, True, False]


def test_a_zero_length_edge_touches_only_what_is_near_its_point():
    """A degenerate edge (both ends equal in float32) is a point, not a line through everything."""
    c = torch.tensor([[1.0, 1.0]])
    point = geometry.Edges(c, c, torch.tensor([True]), torch.zeros(1))
    far_px, far_py = torch.tensor([[4.0], [4.5]]), torch.tensor([[-3.0], [-3.0]])  # a segment 5 m away
    near_px, near_py = torch.tensor([[0.9], [1.1]]), torch.tensor([[1.05], [1.05]])  # passing 5 cm from it
    assert geometry.contact_count_lanes(far_px, far_py, point, 0.1).item() == 0
    assert geometry.contact_count_lanes(near_px, near_py, point, 0.1).item() > 0
    assert geometry.contact_count_lanes(near_px, near_py, point, 0.01).item() == 0
