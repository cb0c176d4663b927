"""A scene refuses unusable input with a message that says which obstacle and why."""

import math

import numpy as np
import pytest
import torch

from sepso_planner.engine.scene import MAX_VERTICES, Bounds, Disc, Obstacle, Scene, scene_from_dicts

BOUNDS = Bounds(0.0, 0.0, 10.0, 10.0)
SQUARE = ((1.0, 1.0), (2.0, 1.0), (2.0, 2.0), (1.0, 2.0))
TRIANGLE = ((5.0, 5.0), (7.0, 5.0), (6.0, 7.0))


def circle(n, r=1.0):
    return tuple((5 + r * math.cos(2 * math.pi * k / n), 5 + r * math.sin(2 * math.pi * k / n)) for k in range(n))


@pytest.mark.parametrize(
    "polygon, reason",
    [
        (((1.0, 1.0), (float("nan"), 1.0), (1.0, 2.0)), "non-finite"),
        (((1.0, 1.0), (float("inf"), 1.0), (1.0, 2.0)), "non-finite"),
        (((1.0, 1.0), (2.0, 1.0)), "at least 3"),
        (((0.0, 0.0), (1.0, 1.0), (2.0, 2.0)), "zero area"),
        (((0.0, 0.0), (4.0, 2.0), (4.0, 0.0), (0.0, 3.0)), "not a simple polygon"),  # bow-tie
        (circle(MAX_VERTICES + 1), f"at most {MAX_VERTICES}"),
    ],
    ids=["nan", "inf", "two-vertices", "collinear", "bow-tie", "too-many-vertices"],
)
def test_unusable_obstacle_is_rejected_with_its_id_and_the_reason(polygon, reason):
    with pytest.raises(ValueError) as err:
        Obstacle("crate-7", polygon)
    assert "crate-7" in str(err.value) and reason in str(err.value)


def test_non_finite_velocity_is_rejected():
    with pytest.raises(ValueError, match="crate-7.*non-finite"):
        Obstacle("crate-7", SQUARE, velocity=(0.0, float("nan")))


def test_obstacles_given_as_dictionaries_are_validated_too():
    with pytest.raises(ValueError, match="'bad'.*zero area"):
        scene_from_dicts([{"id": "bad", "polygon": [(0, 0), (1, 0), (2, 0)]}], (0, 0, 10, 10))


def test_a_polygon_with_the_maximum_vertex_count_is_accepted():
    assert len(Obstacle("round", circle(MAX_VERTICES)).polygon) == MAX_VERTICES


def test_duplicate_ids_are_rejected_naming_the_id():
    with pytest.raises(ValueError, match="duplicate.*'box'"):
        Scene((Obstacle("box", SQUARE), Obstacle("box", TRIANGLE)), BOUNDS)


@pytest.mark.parametrize("radius", [-0.1, float("nan"), float("inf")])
def test_bad_robot_radius_is_rejected(radius):
    with pytest.raises(ValueError, match="robot_radius"):
        Scene((), BOUNDS, radius)


@pytest.mark.parametrize("bounds", [(0, 0, 0, 5), (0, 0, 5, -1), (3, 0, 1, 5)])
def test_empty_bounds_are_rejected(bounds):
    with pytest.raises(ValueError, match="bounds: empty"):
        Bounds(*bounds)


def test_non_finite_bounds_are_rejected():
    with pytest.raises(ValueError, match="bounds: non-finite"):
        Bounds(0, 0, float("nan"), 5)


def test_to_tensors_pads_to_the_capacity_with_invalid_zero_length_edges():
    scene = Scene((Obstacle("box", SQUARE), Obstacle("tri", TRIANGLE)), BOUNDS)
    t = scene.to_tensors(16, "cpu")
    assert t.num_edges == 7
    assert t.edges.c.shape == t.edges.d.shape == (16, 2) and t.edges.valid.shape == (16,)
    assert t.edges.c.dtype == torch.float32 and t.edges.valid.dtype == torch.bool
    assert t.edges.valid.tolist() == [True] * 7 + [False] * 9
    assert torch.equal(t.edges.c[7:], t.edges.d[7:])
    # The real edges chain each polygon counter-clockwise.
    assert torch.equal(t.edges.d[:3], t.edges.c[1:4]) and torch.equal(t.edges.d[3], t.edges.c[0])


def test_clockwise_input_is_stored_counter_clockwise():
    ccw = Scene((Obstacle("box", SQUARE),), BOUNDS).to_tensors(4, "cpu")
    cw = Scene((Obstacle("box", SQUARE[::-1]),), BOUNDS).to_tensors(4, "cpu")
    as_set = lambda t: {(tuple(c), tuple(d)) for c, d in zip(t.edges.c.tolist(), t.edges.d.tolist())}  # noqa: E731
    assert as_set(cw) == as_set(ccw)



def test_rows_walk_each_polygon_counter_clockwise_with_its_velocity_then_the_discs():
    """Polygons of several sizes, clockwise and not, moving and static, then discs; and the moving ones alone."""
    cw_square = SQUARE[::-1]  # walked backwards from its last vertex: the counter-clockwise square
    scene = Scene((Obstacle("tri", TRIANGLE, velocity=(0.5, 0.0)), Obstacle("box", cw_square),
                   Obstacle("box2", cw_square, velocity=(0.0, -1.0))), BOUNDS,
                  discs=(Disc("person", (8.0, 8.0), 0.3, (0.1, 0.2)), Disc("post", (2.0, 8.0), 0.2)))
    starts, ends, velocities, reach = scene.edges()
    ccw = list(cw_square[::-1])
    expected = [(TRIANGLE[i], TRIANGLE[(i + 1) % 3]) for i in range(3)] + [(ccw[i], ccw[(i + 1) % 4]) for i in range(4)] * 2
    assert [(tuple(s), tuple(e)) for s, e in zip(starts[:11], ends[:11])] == expected
    assert starts[11:].tolist() == ends[11:].tolist() == [[8.0, 8.0], [2.0, 8.0]]
    assert velocities.tolist() == [[0.5, 0.0]] * 3 + [[0.0, 0.0]] * 4 + [[0.0, -1.0]] * 4 + [[0.1, 0.2], [0.0, 0.0]]
    assert reach.tolist() == [0.0] * 11 + [0.3, 0.2]
    starts, ends, velocities, reach = scene.edges(moving_only=True)
    assert len(starts) == 3 + 4 + 1 and velocities[-1].tolist() == [0.1, 0.2] and reach.tolist() == [0.0] * 7 + [0.3]

def test_to_tensors_refuses_more_edges_than_the_capacity():
    scene = Scene((Obstacle("box", SQUARE), Obstacle("tri", TRIANGLE)), BOUNDS)
    with pytest.raises(ValueError, match="7 obstacle edges exceed the planner's capacity 6"):
        scene.to_tensors(6, "cpu")


def test_moved_translates_each_obstacle_by_its_velocity_times_dt():
    scene = Scene((Obstacle("walker", SQUARE, velocity=(1.0, -0.5)), Obstacle("pillar", TRIANGLE)), BOUNDS, 0.2)
    later = scene.moved(2.0)
    walker, pillar = later.obstacles
    np.testing.assert_allclose(walker.polygon, np.array(SQUARE) + (2.0, -1.0))
    assert pillar.polygon == TRIANGLE
    assert walker.id == "walker" and walker.velocity == (1.0, -0.5)
    assert later.bounds == scene.bounds and later.robot_radius == 0.2
    assert scene.obstacles[0].polygon == SQUARE  # the original scene is unchanged


def test_a_star_polygon_is_not_simple_although_every_turn_has_the_same_sign():
    star = [(math.cos(4 * math.pi * k / 5), math.sin(4 * math.pi * k / 5)) for k in range(5)]
    with pytest.raises(ValueError, match="'star'.*not a simple polygon"):
        Obstacle("star", star)


def test_a_large_self_crossing_polygon_is_caught_too():
    angles = [2 * math.pi * k / 200 for k in range(200)]
    ring = [(math.cos(a), math.sin(a)) for a in angles]
    ring[10], ring[150] = ring[150], ring[10]  # two far vertices swapped: edges cross
    with pytest.raises(ValueError, match="not a simple polygon"):
        Obstacle("ring", ring)
    Obstacle("circle", [(math.cos(a), math.sin(a)) for a in angles])  # the untouched ring is fine


def _edges_meet(a, b, c, d) -> bool:
    """Reference, one pair at a time: do closed segments ab and cd share a point?"""
    def turn(o, p, q):
        return (p[0] - o[0]) * (q[1] - o[1]) - (p[1] - o[1]) * (q[0] - o[0])

    def within(o, p, q):
        return min(o[0], p[0]) <= q[0] <= max(o[0], p[0]) and min(o[1], p[1]) <= q[1] <= max(o[1], p[1])

    t = turn(a, b, c), turn(a, b, d), turn(c, d, a), turn(c, d, b)
    if t[0] * t[1] < 0 and t[2] * t[3] < 0:
        return True
    return any(z == 0 and within(o, p, q) for z, (o, p, q) in zip(t, ((a, b, c), (a, b, d), (c, d, a), (c, d, b))))


def test_simplicity_agrees_with_a_pair_by_pair_reference_on_grid_polygons_full_of_touching_cases():
    from sepso_planner.engine.scene import _is_simple

    rng = np.random.default_rng(7)
    verdicts = set()
    for _ in range(2000):
        n = int(rng.integers(3, 9))
        poly = rng.integers(0, 4, size=(n, 2)).astype(float)  # a 4x4 grid: collinear and shared points abound
        edges = [(tuple(poly[k]), tuple(poly[(k + 1) % n])) for k in range(n)]
        expected = not any(
            _edges_meet(*edges[i], *edges[j]) for i in range(n) for j in range(i + 2, n) if not (i == 0 and j == n - 1)
        )
        assert _is_simple(poly) == expected, poly.tolist()
        verdicts.add(expected)
    assert verdicts == {True, False}


def test_vertices_that_coincide_in_float32_are_merged():
    """shapely's split leaves such twins; as two vertices they would make a zero-length edge in the kernel."""
    square = ((0.0, 0.0), (1.0, 0.0), (1.0, 1.0 + 1e-15), (1.0, 1.0), (0.0, 1.0))
    obstacle = Obstacle("sq", square)
    assert obstacle.polygon == ((0.0, 0.0), (1.0, 0.0), (1.0, 1.0 + 1e-15), (0.0, 1.0))
    assert Scene((obstacle,), Bounds(-1, -1, 2, 2)).num_edges == 4
    closing = Obstacle("c", ((0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1e-12, 0.0)))  # the last twins the first
    assert closing.polygon == ((0.0, 0.0), (1.0, 0.0), (0.0, 1.0))


def test_a_polygon_of_fewer_than_three_distinct_vertices_is_refused():
    with pytest.raises(ValueError, match="3 distinct vertices"):
        Obstacle("needle", ((0.0, 0.0), (1.0, 0.0), (1.0, 1e-12)))
