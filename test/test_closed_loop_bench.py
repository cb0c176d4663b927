"""Smoke test of the closed-loop benchmark: its collision check and a short episode."""

import numpy as np

from sepso_planner.benchmarks import closed_loop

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
