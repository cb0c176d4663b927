"""The map as the planner sees it: OccupancyGrid values checked and thresholded, and a static check that is
conservative against the grid itself (exact distances to the occupied cells' squares, shapely)."""

import math

import numpy as np
import pytest
import torch
from shapely.geometry import LineString, Point, box
from shapely.ops import unary_union

from sepso_planner.engine import geometry, hyperparams
from sepso_planner.engine.config import PlannerConfig
from sepso_planner.engine.grid_map import GridMap, MapError
from sepso_planner.engine.planner import Planner
from sepso_planner.engine.scene import Disc, Obstacle, Scene


def random_grid(seed, shape=(30, 40), share=0.03, resolution=0.1, origin=(-1.0, 0.5)):
    rng = np.random.default_rng(seed)
    values = np.where(rng.random(shape) < share, 100, 0).astype(np.int8)
    return GridMap.from_values(values.reshape(-1), shape[1], shape[0], resolution, (*origin, 0.0))


def occupied_shape(grid: GridMap):
    """The occupied cells as one shapely geometry of squares, plus everything outside the map."""
    rows, cols = np.nonzero(grid.occupied)
    x0, y0, r = grid.origin[0], grid.origin[1], grid.resolution
    cells = [box(x0 + c * r, y0 + w * r, x0 + (c + 1) * r, y0 + (w + 1) * r) for w, c in zip(rows, cols)]
    b = grid.bounds
    outside = box(b.xmin - 10, b.ymin - 10, b.xmax + 10, b.ymax + 10).difference(box(b.xmin, b.ymin, b.xmax, b.ymax))
    return unary_union(cells + [outside])


def grid_counts(grid, segments, radius, samples=16):
    edges = Scene((), grid.bounds, radius, grid=grid).to_tensors(16, "cpu", torch.float64, grid_samples=samples).edges
    return geometry.contact_count(torch.tensor(np.asarray(segments), dtype=torch.float64), edges, radius)


@pytest.mark.parametrize("seed", range(3))
def test_cell_clearance_never_exceeds_the_exact_distance_from_any_point_of_the_cell(seed):
    grid = random_grid(seed)
    walls = occupied_shape(grid)
    rng = np.random.default_rng(100 + seed)
    b = grid.bounds
    for x, y in zip(rng.uniform(b.xmin, b.xmax, 300), rng.uniform(b.ymin, b.ymax, 300)):
        row, col = grid.cell_of(x, y)
        assert grid.clearance[row, col] <= walls.distance(Point(x, y)) + 1e-6


@pytest.mark.parametrize("seed, radius", [(0, 0.0), (1, 0.1), (2, 0.25), (3, 0.05)])
def test_no_accepted_segment_comes_within_the_radius_of_an_occupied_cell(seed, radius):
    grid = random_grid(seed)
    walls = occupied_shape(grid)
    rng = np.random.default_rng(seed)
    b = grid.bounds
    starts = np.stack([rng.uniform(b.xmin, b.xmax, 600), rng.uniform(b.ymin, b.ymax, 600)], axis=1)
    segments = np.stack([starts, starts + rng.normal(0.0, 0.6, (600, 2))], axis=1)  # (600, 2, 2)
    accepted = (grid_counts(grid, segments, radius) == 0).numpy()
    distance = np.array([walls.distance(LineString(s)) for s in segments])
    assert accepted.sum() >= 30  # the test has teeth: many segments were accepted
    assert (distance[accepted] > radius).all(), segments[accepted & (distance <= radius)][:3]


def test_the_check_gives_away_at_most_one_and_a_half_cell_diagonals_plus_half_a_sample_spacing():
    """The grid's bound loses a diagonal, the point's place in its cell up to half another; the samples half a spacing."""
    grid = random_grid(5, share=0.01)
    walls = occupied_shape(grid)
    rng = np.random.default_rng(5)
    b, radius, samples = grid.bounds, 0.1, 16
    starts = np.stack([rng.uniform(b.xmin, b.xmax, 600), rng.uniform(b.ymin, b.ymax, 600)], axis=1)
    segments = np.stack([starts, starts + rng.normal(0.0, 0.4, (600, 2))], axis=1)
    refused = (grid_counts(grid, segments, radius, samples) > 0).numpy()
    slack = 1.5 * math.sqrt(2) * grid.resolution + np.linalg.norm(segments[:, 1] - segments[:, 0], axis=1) / (2 * samples)
    distance = np.array([walls.distance(LineString(s)) for s in segments])
    clearly_free = distance > radius + slack + 1e-6
    assert clearly_free.sum() >= 30 and not (refused & clearly_free).any()


def test_unknown_cells_are_obstacles_unless_told_otherwise():
    values = np.array([0, -1, 50, 65, 100, 0], dtype=np.int8)
    default = GridMap.from_values(values, 3, 2, 0.5, (0.0, 0.0, 0.0))
    assert default.occupied.tolist() == [[False, True, False], [True, True, False]]
    lenient = GridMap.from_values(values, 3, 2, 0.5, (0.0, 0.0, 0.0), occupied_threshold=50, unknown_is_occupied=False)
    assert lenient.occupied.tolist() == [[False, False, True], [True, True, False]]


def test_row_zero_is_the_lowest_y_and_the_map_covers_its_cells():
    values = np.zeros((4, 5), dtype=np.int8)
    values[0, 4] = 100  # the bottom-right cell
    grid = GridMap.from_values(values.reshape(-1), 5, 4, 0.25, (1.0, -2.0, 0.0))
    assert grid.cell_of(2.2, -1.9) == (0, 4) and grid.occupied[grid.cell_of(2.2, -1.9)]
    assert (grid.bounds.xmin, grid.bounds.ymin, grid.bounds.xmax, grid.bounds.ymax) == (1.0, -2.0, 2.25, -1.0)
    assert grid.cell_of(0.9, -1.5) is None


@pytest.mark.parametrize("kwargs, field, reason", [
    ({"width": 0}, "info.width", "whole number > 0"),
    ({"height": -3}, "info.height", "whole number > 0"),
    ({"values": np.zeros(5, dtype=np.int8)}, "data", "has 5 values, width x height is 6"),
    ({"resolution": float("nan")}, "info.resolution", "finite number > 0"),
    ({"resolution": 0.0}, "info.resolution", "finite number > 0"),
    ({"origin": (float("inf"), 0.0, 0.0)}, "info.origin", "non-finite"),
    ({"origin": (0.0, 0.0, 0.3)}, "info.origin.orientation", "rotated map"),
    ({"origin": (2e5, 0.0, 0.0)}, "info.origin", "beyond"),
    ({"width": 5000, "height": 5000, "values": np.zeros(25_000_000, dtype=np.int8)}, "info", "at most"),
])
def test_bad_maps_are_refused_naming_the_field(kwargs, field, reason):
    args = {"values": np.zeros(6, dtype=np.int8), "width": 3, "height": 2, "resolution": 0.1, "origin": (0.0, 0.0, 0.0)}
    args.update(kwargs)
    with pytest.raises(MapError) as err:
        GridMap.from_values(**args)
    assert err.value.field == field and reason in err.value.reason


def test_a_full_turn_of_yaw_is_no_rotation():
    GridMap.from_values(np.zeros(6, dtype=np.int8), 3, 2, 0.1, (0.0, 0.0, 2 * math.pi))


def corridor_map():
    """A 6 x 4 m room at 5 cm with a wall across the middle, open only near the top."""
    values = np.zeros((80, 120), dtype=np.int8)
    values[:62, 58:62] = 100
    values[[0, -1], :] = values[:, [0, -1]] = 100
    return GridMap.from_values(values.reshape(-1), 120, 80, 0.05, (0.0, 0.0, 0.0))


def test_the_planner_finds_the_gap_in_a_wall_and_keeps_its_radius_clear_of_every_cell():
    grid = corridor_map()
    walker = Obstacle("cart", ((4.0, 1.0), (4.4, 1.0), (4.4, 1.4), (4.0, 1.4)), (0.05, 0.0))
    scene = Scene((walker,), grid.bounds, 0.1, grid=grid)
    cfg = PlannerConfig(groups=8, particles=40, waypoints=8, compile=False, seed=1)
    result = Planner(cfg, hyperparams.load(hyperparams.shipped("paper_sepso_path"))).plan(scene, (1.0, 1.0), (5.0, 1.0))
    assert result.ok and result.collision_free
    line = LineString(result.waypoints)
    assert occupied_shape(grid).distance(line) > scene.robot_radius
    assert line.distance(box(4.0, 1.0, 4.4, 1.4)) > scene.robot_radius
    assert max(y for _, y in result.waypoints) > 3.1 - scene.robot_radius  # it went through the gap


def test_a_start_in_a_wall_is_refused():
    grid = corridor_map()
    cfg = PlannerConfig(groups=8, particles=16, compile=False)
    result = Planner(cfg, hyperparams.load(hyperparams.shipped("paper_sepso_path"))).plan(
        Scene((), grid.bounds, 0.1, grid=grid), (3.0, 1.0), (5.0, 1.0))
    assert result.status.name == "START_IN_COLLISION"


def maze_map():
    """A 6 x 4 m room at 5 cm with two staggered walls: the way from left to right snakes up, then down."""
    values = np.zeros((80, 120), dtype=np.int8)
    values[:64, 38:42] = 100  # open above y = 3.2
    values[16:, 78:82] = 100  # open below y = 0.8
    values[[0, -1], :] = values[:, [0, -1]] = 100
    return GridMap.from_values(values.reshape(-1), 120, 80, 0.05, (0.0, 0.0, 0.0))


def test_a_grid_route_snakes_through_the_gaps_and_keeps_the_radius():
    from sepso_planner.engine.grid_route import route

    grid = maze_map()
    points = route(grid, (0.6, 1.0), (5.4, 3.0), 0.15, 16)
    assert points.shape == (16, 2)
    assert points[:, 1].max() > 3.2 and points[:, 1].min() < 0.8  # over the first wall, under the second
    cells = [grid.cell_of(x, y) for x, y in points]
    assert all(c is not None and grid.clearance[c] > 0.15 for c in cells)


def test_the_grid_route_prior_is_clear_of_every_wall_at_the_radius():
    from sepso_planner.engine.grid_route import route

    grid = maze_map()
    points = route(grid, (0.6, 1.0), (5.4, 3.0), 0.15, 16)
    line = LineString(np.concatenate([[(0.6, 1.0)], points, [(5.4, 3.0)]]))
    assert occupied_shape(grid).distance(line) > 0.15  # its legs too, not only its points: no corner is cut


def test_the_grid_route_keeps_off_a_walker_when_another_way_is_open():
    from sepso_planner.engine.grid_route import route

    values = np.zeros((60, 60), dtype=np.int8)
    values[20:40, 20:40] = 100  # a pillar in a 3 m room: a way round it above and below
    grid = GridMap.from_values(values.reshape(-1), 60, 60, 0.05, (0.0, 0.0, 0.0))
    start, goal = (0.4, 1.5), (2.6, 1.5)
    free_way = route(grid, start, goal, 0.1, 8)
    side = np.sign(free_way[:, 1].mean() - 1.5)  # the way the route takes round an empty room
    walker = np.array([[1.5, 1.5 + side * 0.8, 0.3]])  # (x, y, reach) standing in that way
    other = route(grid, start, goal, 0.1, 8, keep_off=walker)
    assert np.sign(other[:, 1].mean() - 1.5) == -side
    assert np.linalg.norm(other - walker[0, :2], axis=1).min() > 0.3 + 0.1
    shut = np.array([[1.5, 2.55, 0.5], [1.5, 0.45, 0.5]])  # both ways shut: the walls alone decide
    assert route(grid, start, goal, 0.1, 8, keep_off=shut) is not None


def test_swept_circles_cover_the_track_of_a_mover_the_robot_could_meet_and_leave_far_ones_where_they_are():
    from sepso_planner.engine.grid_route import swept

    circles = np.array([[1.0, 0.0, 0.3, 0.5, 0.0],  # 1 m away, 0.5 m/s: met within 4 s
                        [40.0, 0.0, 0.3, -0.5, 0.0]])  # 40 m away: not within 4 s even head-on
    out = swept(circles, 4.0, (0.0, 0.0), 0.5)
    track, far = out[out[:, 0] < 20], out[out[:, 0] > 20]
    np.testing.assert_allclose(far, [[40.0, 0.0, 0.3]])  # where it is now
    np.testing.assert_allclose(track[[0, -1], 0], [1.0, 3.0])  # now, and 4 s on
    assert np.diff(track[:, 0]).max() <= 0.3 + 1e-12 and np.all(track[:, 2] == 0.3)  # copies a reach apart at most


def crossing_room():
    """A 6 x 4 m room, a robot crossing it along y = 2 at 0.5 m/s, and a walker that meets it at x = 3 in 3 s."""
    values = np.zeros((80, 120), dtype=np.int8)
    values[0, :] = values[-1, :] = values[:, 0] = values[:, -1] = 100
    grid = GridMap.from_values(values.reshape(-1), 120, 80, 0.05, (0.0, 0.0, 0.0))
    return grid, Disc("walker", (3.0, 0.8), 0.3, (0.0, 0.4))


@pytest.mark.parametrize("walker_from_the_start", [True, False])
def test_with_prediction_a_short_plan_keeps_off_where_a_walker_will_be(walker_from_the_start):
    # Two iterations a plan, as on a loaded map: too few to find a way round a walker from the last path
    # alone. When the last path would meet a mover, a grid route that keeps off the walker's track over
    # the horizon seeds the next plan; without it the path met the walker again (Q_p = 1).
    grid, walker = crossing_room()
    cfg = PlannerConfig(compile=False, seed=3, max_iterations=2, use_at=False, prediction_horizon_s=4.0,
                        robot_speed=0.5)
    planner = Planner(cfg, hyperparams.load(hyperparams.shipped("paper_sepso_path")))
    start, goal = (1.5, 2.0), (5.5, 2.0)
    crossed = Scene((), grid.bounds, 0.1, (walker,), grid)
    first = planner.plan(crossed if walker_from_the_start else Scene((), grid.bounds, 0.1, grid=grid), start, goal)
    assert first.ok and (walker_from_the_start or first.length == pytest.approx(4.0, abs=0.01))  # unseen: straight
    result = planner.plan(crossed, start, goal)
    assert result.ok and result.collision_free and result.predicted_contacts == 0


def test_a_mover_that_no_route_avoids_costs_a_route_every_other_frame_not_every_frame(monkeypatch):
    from sepso_planner.engine import planner as planner_module

    values = np.zeros((40, 120), dtype=np.int8)
    values[0, :] = values[-1, :] = values[:, 0] = values[:, -1] = 100  # a 6 x 2 m hall
    grid = GridMap.from_values(values.reshape(-1), 120, 40, 0.05, (0.0, 0.0, 0.0))
    walker = Disc("walker", (4.0, 1.0), 0.25, (-0.4, 0.0))  # coming down the hall at the robot
    scene = Scene((), grid.bounds, 0.1, (walker,), grid)
    routes = []
    real = planner_module.route
    monkeypatch.setattr(planner_module, "route", lambda *a, **k: routes.append(1) or real(*a, **k))
    cfg = PlannerConfig(compile=False, seed=3, max_iterations=2, use_at=False, prediction_horizon_s=4.0,
                        robot_speed=0.5, prediction_spread=0.4)  # its clearance grows past the hall's width
    planner = Planner(cfg, hyperparams.load(hyperparams.shipped("paper_sepso_path")))
    routed = []
    for _ in range(5):
        before = len(routes)
        result = planner.plan(scene, (0.5, 1.0), (5.5, 1.0))
        assert result.ok and result.predicted_contacts > 0
        routed.append(len(routes) - before)
    assert routed == [1, 1, 0, 1, 0]  # the first plan, then a route for the mover only after a frame without one


def test_keep_corners_places_every_corner_and_spreads_the_rest_by_length():
    from sepso_planner.engine.grid_route import keep_corners

    corners = np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 1.0]])  # legs of 3 m and 1 m
    points = keep_corners(corners, 5)
    assert any(np.allclose(p, (3.0, 0.0)) for p in points)
    np.testing.assert_allclose(points, [[0.75, 0.0], [1.5, 0.0], [2.25, 0.0], [3.0, 0.0], [3.0, 0.5]])
    assert keep_corners(np.array([[0, 0], [1, 0], [1, 1], [2, 1], [2, 2]], dtype=float), 2).shape == (2, 2)


def test_no_grid_route_into_a_closed_room():
    from sepso_planner.engine.grid_route import route

    values = np.zeros((40, 40), dtype=np.int8)
    values[10:30, 10] = values[10:30, 29] = values[10, 10:30] = values[29, 10:30] = 100
    grid = GridMap.from_values(values.reshape(-1), 40, 40, 0.1, (0.0, 0.0, 0.0))
    assert route(grid, (0.5, 0.5), (2.0, 2.0), 0.05, 8) is None


def test_on_a_maze_the_planner_starts_from_the_grid_route_and_finds_the_snaking_path():
    grid = maze_map()
    scene = Scene((), grid.bounds, 0.1, grid=grid)
    cfg = PlannerConfig(groups=8, particles=40, waypoints=12, compile=False, seed=2)
    planner = Planner(cfg, hyperparams.load(hyperparams.shipped("paper_sepso_path")))
    result = planner.plan(scene, (0.6, 1.0), (5.4, 3.0))
    assert result.ok and result.collision_free
    assert occupied_shape(grid).distance(LineString(result.waypoints)) > scene.robot_radius
    moved = planner.plan(scene, (0.6, 1.0), (3.0, 2.0))  # the goal jumps between the walls: a new route
    assert moved.ok and moved.collision_free and moved.waypoints[:, 1].max() > 3.2 - scene.robot_radius


def test_the_warehouse_route_takes_the_shorter_diagonal_way_round_the_shelf():
    from sepso_sim import scenario as scenario_io
    from sepso_planner.engine.grid_route import route

    warehouse = scenario_io.load("warehouse")
    start, goal = np.array(warehouse.start.position), np.array(warehouse.goal.position)
    full = np.concatenate([[start], route(warehouse.grid, start, goal, 0.08, 16), [goal]])
    # round the shelf's left end, diagonally: 25.5 m; 8 neighbours alone measure that way long and took the
    # axis-aligned way round its right end, 26.5 m (the optimum's lower bound is 24.55 m)
    assert full[full[:, 0] < 0.0, 1].max() > 9.0  # up past the shelf's left end (the right-hand way stays below 6.1)
    assert np.linalg.norm(np.diff(full, axis=0), axis=1).sum() < 26.0
