"""The visibility graph's optimum on hand-drawn maps whose shortest length is known."""

import math

import numpy as np
import pytest
from shapely.geometry import LineString, Polygon

from sepso_sim.frames import stepped_frames
from benchlib.visibility_graph import shortest_path
from sepso_sim import scenario as scenario_io

SQUARE = [(1, 1), (2, 1), (2, 2), (1, 2)]
L_SHAPE = [(0, 0), (3, 0), (3, 1), (1, 1), (1, 3), (0, 3)]
U_SHAPE = [(0, 0), (4, 0), (4, 4), (3, 4), (3, 1), (1, 1), (1, 4), (0, 4)]  # open towards +y


def enters_interior(waypoints, polygons) -> bool:
    """True if the polyline meets some polygon shrunk by 1 µm (touching is allowed)."""
    line = LineString(waypoints)
    return any(line.intersects(Polygon(p).buffer(-1e-6)) for p in polygons)


def test_empty_map_is_the_straight_line():
    best = shortest_path([], (0, 0), (3, 4))
    assert best.length == pytest.approx(5.0)
    np.testing.assert_allclose(best.waypoints, [[0, 0], [3, 4]])


def test_square_between_start_and_goal_detours_over_two_corners():
    best = shortest_path([SQUARE], (0, 1.5), (3, 1.5))
    assert best.length == pytest.approx(1 + 2 * math.hypot(1, 0.5))
    assert len(best.waypoints) == 4


def test_clockwise_polygon_gives_the_same_detour():
    best = shortest_path([SQUARE[::-1]], (0, 1.5), (3, 1.5))
    assert best.length == pytest.approx(1 + 2 * math.hypot(1, 0.5))


def test_path_may_run_along_an_edge_and_touch_a_vertex():
    along = shortest_path([[(1, 0), (3, 0), (3, 1), (1, 1)]], (0, 0), (4, 0))
    assert along.length == pytest.approx(4.0)
    touching = shortest_path([[(1, 1), (2, 0), (3, 1), (2, 2)]], (0, 0), (4, 0))  # a diamond standing on y = 0
    assert touching.length == pytest.approx(4.0)


def test_l_trap_goes_round_the_arm():
    best = shortest_path([L_SHAPE], (2, 2), (-1, -1))
    assert best.length == pytest.approx(math.sqrt(2) + 1 + math.sqrt(17))
    assert not enters_interior(best.waypoints, [L_SHAPE])


def test_u_trap_climbs_out_of_the_slot_first():
    best = shortest_path([U_SHAPE], (2, 2), (2, -1))
    assert best.length == pytest.approx(2 * math.sqrt(5) + 5)
    assert not enters_interior(best.waypoints, [U_SHAPE])


def test_diagonal_through_a_square_corner_to_corner_is_blocked():
    best = shortest_path([SQUARE], (0, 0), (3, 3))
    assert best.length == pytest.approx(2 * math.hypot(2, 1))  # via the corner (2, 1) or (1, 2)


def test_start_or_goal_inside_an_obstacle_has_no_path():
    assert shortest_path([SQUARE], (1.5, 1.5), (3, 3)) is None
    assert shortest_path([SQUARE], (0, 0), (1.2, 1.7)) is None
    assert shortest_path([SQUARE], (0, 0), (2, 1.5)) is not None  # on the boundary is not inside


def test_a_closed_wall_around_the_goal_leaves_no_path():
    outer = [(0, 0), (6, 0), (6, 6), (0, 6)]
    walls = [[(0, 0), (6, 0), (6, 1), (0, 1)], [(0, 5), (6, 5), (6, 6), (0, 6)],
             [(0, 1), (1, 1), (1, 5), (0, 5)], [(5, 1), (6, 1), (6, 5), (5, 5)]]
    assert shortest_path(walls, (3, 3), (7, 7)) is None
    assert shortest_path([outer], (7, 7), (8, 8)).length == pytest.approx(math.sqrt(2))


def test_overlapping_obstacles_are_both_avoided():
    a = [(1, 0), (2, 0), (2, 2), (1, 2)]
    b = [(1.5, -1), (2.5, -1), (2.5, 1), (1.5, 1)]
    best = shortest_path([a, b], (0, 0.5), (4, 0.5))
    assert best is not None and not enters_interior(best.waypoints, [a, b])


def test_radius_inflates_the_obstacles():
    plain = shortest_path([SQUARE], (0, 1.5), (3, 1.5)).length
    grown = shortest_path([SQUARE], (0, 1.5), (3, 1.5), radius=0.1)
    assert grown.length > plain
    assert LineString(grown.waypoints).distance(Polygon(SQUARE)) >= 0.1 - 1e-9


@pytest.mark.parametrize("name", ["paper", "nonconvex"])
def test_shipped_frames_give_a_path_that_enters_no_obstacle(name):
    for scene, start, goal in stepped_frames(scenario_io.load(name), 2):
        polygons = [o.polygon for o in scene.obstacles]
        best = shortest_path(polygons, start, goal)
        assert best is not None and not enters_interior(best.waypoints, polygons)
        assert best.length >= math.dist(start, goal) - 1e-12


def test_bounds_keep_the_path_inside_as_the_search_box_keeps_sepso():
    from sepso_planner.engine.scene import Bounds

    wall = [(1.0, -1.0), (2.0, -1.0), (2.0, 5.0), (1.0, 5.0)]  # the short way round is below y = -1
    free = shortest_path([wall], (0.0, 0.0), (3.0, 0.0))
    assert free.waypoints[:, 1].min() == pytest.approx(-1.0)
    boxed = shortest_path([wall], (0.0, 0.0), (3.0, 0.0), bounds=Bounds(-0.5, -0.5, 3.5, 5.5))
    assert boxed.waypoints[:, 1].min() >= -0.5 and boxed.waypoints[:, 1].max() == pytest.approx(5.0)  # over the top
    assert shortest_path([wall], (0.0, 0.0), (3.0, 0.0), bounds=Bounds(-0.5, -0.5, 3.5, 4.0)) is None  # shut in
