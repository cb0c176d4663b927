"""Smoke test of the closed-loop benchmark: its collision check and a short episode."""

import json

import numpy as np
import pytest
import torch

import closed_loop
from sepso_planner.engine.geometry import contact_count

SQUARE = np.array([[1.0, 1.0], [2.0, 1.0], [2.0, 2.0], [1.0, 2.0]])


def still(*polygons, discs=()) -> closed_loop.Movers:
    """Movers at one instant: ``polygons`` and ``discs`` as ``(centre, radius)``."""
    return closed_loop.Movers(list(polygons), np.array([c for c, _ in discs], dtype=float).reshape(-1, 2),
                              np.array([r for _, r in discs], dtype=float))


def test_a_disc_driving_into_a_square_touches_it_and_one_passing_by_does_not():
    args = dict(before=still(SQUARE), after=still(SQUARE), radius=0.05, substeps=10)
    assert closed_loop.touches(np.array([[0.5, 1.5], [1.2, 1.5]]), **args)
    assert not closed_loop.touches(np.array([[0.5, 0.5], [2.5, 0.5]]), **args)


def test_an_obstacle_sweeping_over_a_still_robot_is_a_collision():
    robot = np.array([[2.5, 1.5], [2.5, 1.5]])
    assert closed_loop.touches(robot, still(SQUARE), still(SQUARE + np.array([1.0, 0.0])), 0.05, 10)
    assert closed_loop.touches(robot, still(discs=[((1.0, 1.5), 0.2)]), still(discs=[((3.0, 1.5), 0.2)]), 0.05, 10)


def test_the_robot_is_judged_on_the_corner_it_drove_round_not_on_the_shortcut():
    corner = np.array([[0.0, 0.5], [0.97, 1.5], [0.0, 2.5]])  # out to 3 cm from the square's left side and back
    assert closed_loop.touches(corner, still(SQUARE), still(SQUARE), 0.05, 10)
    assert not closed_loop.touches(corner[[0, 2]], still(SQUARE), still(SQUARE), 0.05, 10)  # the chord misses it


def test_a_wall_anywhere_along_the_drive_is_a_collision_between_the_instants():
    from shapely.geometry import box

    wall = box(1.0, 0.0, 1.01, 4.0)  # a 1 cm wall the 10 instants of a 2 m drive step over
    drive = np.array([[0.0, 2.0], [2.0, 2.0]])
    assert closed_loop.touches(drive, still(), still(), 0.05, 10, walls=wall)
    assert not closed_loop.touches(drive, still(), still(), 0.05, 10)


def test_a_short_episode_reports_its_figures():
    planner = closed_loop.make_planner("cpu", compile_=False)
    settings = closed_loop.LoopSettings(max_frames=3)
    episode = closed_loop.run_episode(planner, closed_loop.make_world("random", 1, "random", settings), 1, settings)
    assert episode.frames <= 3 and len(episode.plan_ms) == episode.frames
    row = closed_loop.summarise("random", "random", False, [episode], [1])
    assert {"world", "mode", "prediction", "seeds", "arrival_rate", "collisions", "mean_time_to_goal_s",
            "mean_plan_ms"} <= set(row)


def test_a_map_episode_drives_the_node_engine_between_walls_and_movers():
    settings = closed_loop.replace(closed_loop.MAP_LOOP, max_frames=4)
    world = closed_loop.make_world("depot", 1000, "bounce", settings)
    assert world.walls is not None and len(world.sim.discs()) == 5 and len(world.sim.obstacles()) == 5
    assert np.linalg.norm(world.goal - world.start) >= 10.0
    planner = closed_loop.make_planner("cpu", False, 4.0, settings, world="depot")
    assert planner.config.grid_capacity and planner.config.waypoints == 16 and planner.config.predicts
    episode = closed_loop.run_episode(planner, world, 1000, settings)
    assert episode.frames == 4 and not episode.collided and episode.travelled_m > 0


def square_scene(radius=0.08):
    from sepso_planner.engine.scene import Bounds, Obstacle, Scene

    return Scene((Obstacle("box", [tuple(p) for p in SQUARE]),), Bounds(0.0, 0.0, 4.0, 4.0), radius)


def test_an_occupied_goal_stages_the_robot_at_the_nearest_free_point():
    from shapely.geometry import Point, Polygon

    goal = np.array([1.5, 1.5])  # the square's centre
    staging = closed_loop.staging_point(square_scene(), goal, clearance=0.13)
    assert Point(*staging).distance(Polygon(SQUARE)) > 0.13
    assert np.linalg.norm(staging - goal) < 0.71  # half the side plus the clearance, rounded up to a ring


def test_a_robot_inside_the_margin_backs_straight_away_from_the_obstacle():
    route = closed_loop.backing_off(square_scene(), np.array([2.05, 1.5]), step=0.15)
    np.testing.assert_allclose(route, [[2.05, 1.5], [2.20, 1.5]])


def test_with_prediction_the_closed_loop_planner_sees_moving_obstacles():
    planner = closed_loop.make_planner("cpu", compile_=False, horizon=4.0)
    assert planner.config.predicts and planner.config.robot_speed == closed_loop.LoopSettings.speed


def test_the_benchmark_prints_and_writes_both_settings(tmp_path, capsys):
    out = tmp_path / "closed_loop.json"
    argv = ["--seeds", "1", "--first-seed", "1000", "--modes", "bounce", "--max-frames", "2", "--no-compile",
            "--json", str(out)]
    assert closed_loop.main(argv) == 0
    rows = json.loads(out.read_text())
    assert [(r["world"], r["mode"], r["prediction"]) for r in rows] == [("random", "bounce", False), ("random", "bounce", True)]
    assert rows[0]["first_seed"] == 1000
    assert "arrived" in capsys.readouterr().out


@pytest.mark.parametrize("start, end", [((0.5, 1.5), (2.5, 1.5)), ((0.5, 0.93), (2.5, 0.93)), ((0.5, 0.5), (2.5, 0.5)),
                                        ((2.04, 0.5), (2.04, 2.5)), ((1.2, 1.2), (1.8, 1.8))])
def test_the_disc_check_agrees_with_the_engine_on_still_obstacles(start, end):
    radius = 0.05
    shapely_says = closed_loop.touches(np.array([start, end]), still(SQUARE), still(SQUARE), radius, 50)
    tensors = square_scene(radius).to_tensors(16, "cpu", torch.float64)
    engine_says = bool(contact_count(torch.tensor([[start, end]], dtype=torch.float64), tensors.edges, radius)[0] > 0)
    assert shapely_says == engine_says
