"""Smoke test of the closed-loop benchmark: its collision check and a short episode."""

import json

import numpy as np
import pytest
import torch

import closed_loop
from sepso_planner.engine.geometry import contact_count

SQUARE = np.array([[1.0, 1.0], [2.0, 1.0], [2.0, 2.0], [1.0, 2.0]])


def test_a_disc_driving_into_a_square_touches_it_and_one_passing_by_does_not():
    args = dict(polygons_before=[SQUARE], polygons_after=[SQUARE], radius=0.05, substeps=10)
    assert closed_loop.touches(np.array([0.5, 1.5]), robot_after=np.array([1.2, 1.5]), **args)
    assert not closed_loop.touches(np.array([0.5, 0.5]), robot_after=np.array([2.5, 0.5]), **args)


def test_an_obstacle_sweeping_over_a_still_robot_is_a_collision():
    moved = SQUARE + np.array([1.0, 0.0])
    robot = np.array([2.5, 1.5])
    assert closed_loop.touches(robot, [SQUARE], [moved], 0.05, 10, robot)


def test_a_short_episode_reports_its_figures():
    planner = closed_loop.make_planner("cpu", compile_=False)
    settings = closed_loop.LoopSettings(max_frames=3)
    episode = closed_loop.run_episode(planner, seed=1, mode="random", s=settings)
    assert episode.frames <= 3 and len(episode.plan_ms) == episode.frames
    row = closed_loop.summarise("random", False, [episode])
    assert {"mode", "prediction", "seeds", "arrival_rate", "collisions", "mean_time_to_goal_s", "mean_plan_ms"} <= set(row)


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
    argv = ["--seeds", "1", "--modes", "bounce", "--max-frames", "2", "--no-compile", "--json", str(out)]
    assert closed_loop.main(argv) == 0
    rows = json.loads(out.read_text())
    assert [(r["mode"], r["prediction"]) for r in rows] == [("bounce", False), ("bounce", True)]
    assert "arrived" in capsys.readouterr().out


@pytest.mark.parametrize("start, end", [((0.5, 1.5), (2.5, 1.5)), ((0.5, 0.93), (2.5, 0.93)), ((0.5, 0.5), (2.5, 0.5)),
                                        ((2.04, 0.5), (2.04, 2.5)), ((1.2, 1.2), (1.8, 1.8))])
def test_the_disc_check_agrees_with_the_engine_on_still_obstacles(start, end):
    radius = 0.05
    robot, after = np.array(start), np.array(end)
    shapely_says = closed_loop.touches(robot, [SQUARE], [SQUARE], radius, 50, after)
    tensors = square_scene(radius).to_tensors(16, "cpu", torch.float64)
    engine_says = bool(contact_count(torch.tensor([[start, end]], dtype=torch.float64), tensors.edges, radius)[0] > 0)
    assert shapely_says == engine_says
