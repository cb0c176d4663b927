"""Smoke test of the closed-loop benchmark: its collision check and a short episode."""

import json

import numpy as np
import pytest
import torch

import closed_loop
from benchlib.graph_peers import GraphPeer
from benchlib.loop_judge import Movers, free_had_they_coasted, touches
from sepso_planner.engine.geometry import contact_count
from sepso_planner.engine.status import PlanStatus

SQUARE = np.array([[1.0, 1.0], [2.0, 1.0], [2.0, 2.0], [1.0, 2.0]])


def still(*polygons, discs=(), velocities=None, disc_velocities=None) -> Movers:
    """Movers at one instant: ``polygons`` and ``discs`` as ``(centre, radius)``; velocities (m/s) zero unless given."""
    rows = lambda values, n: np.zeros((n, 2)) if values is None else np.array(values, dtype=float)  # noqa: E731
    return Movers(list(polygons), np.array([c for c, _ in discs], dtype=float).reshape(-1, 2),
                  np.array([r for _, r in discs], dtype=float), rows(velocities, len(polygons)),
                  rows(disc_velocities, len(discs)))


def drove(*points, dt=1.0):
    """Times and points of a drive at constant speed through ``points`` over ``dt`` seconds."""
    pts = np.array(points, dtype=float)
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
    return (arc / arc[-1] * dt if arc[-1] > 0 else np.linspace(0.0, dt, len(pts))), pts


def test_a_disc_driving_into_a_square_touches_it_and_one_passing_by_does_not():
    assert touches(*drove((0.5, 1.5), (1.2, 1.5)), still(SQUARE), still(SQUARE), 0.05, 1.0)
    assert not touches(*drove((0.5, 0.5), (2.5, 0.5)), still(SQUARE), still(SQUARE), 0.05, 1.0)


def test_an_obstacle_sweeping_over_a_still_robot_is_a_collision():
    robot = drove((2.5, 1.5), (2.5, 1.5))
    assert touches(*robot, still(SQUARE), still(SQUARE + np.array([1.0, 0.0])), 0.05, 1.0)
    assert touches(*robot, still(discs=[((1.0, 1.5), 0.2)]), still(discs=[((3.0, 1.5), 0.2)]), 0.05, 1.0)
    assert not touches(*robot, still(discs=[((1.0, 2.0), 0.2)]), still(discs=[((3.0, 2.0), 0.2)]), 0.05, 1.0)


def test_a_thin_fast_obstacle_between_the_old_ten_instants_is_still_a_collision():
    bar = np.array([[0.0, 0.0], [0.01, 0.0], [0.01, 3.0], [0.0, 3.0]])  # 1 cm wide, crossing 3 m in the frame
    robot = drove((1.05, 1.5), (1.05, 1.5))  # at 0.3 m steps the bar is at 0.9 and 1.2: 14 cm off either way
    assert touches(*robot, still(bar), still(bar + np.array([3.0, 0.0])), 0.05, 1.0)
    assert not touches(*robot, still(bar), still(bar + np.array([0.5, 0.0])), 0.05, 1.0)  # stops short


def test_the_robot_and_an_obstacle_crossing_the_same_point_at_different_times_do_not_touch():
    square = SQUARE - np.array([1.0, 0.0])  # x 0-1, y 1-2, moving up 2 m; the robot crosses y 1.5 first
    robot = drove((0.5, 0.0), (0.5, 3.0))
    assert touches(*robot, still(square), still(square + np.array([0.0, 2.0])), 0.05, 1.0)  # they meet
    away = drove((0.5, 3.0), (0.5, 3.0), (0.5, 3.0))  # standing above it all the frame: the square stops at y 4
    assert touches(*away, still(square), still(square + np.array([0.0, 2.0])), 0.05, 1.0)
    early = drove((0.5, -1.0), (0.5, -1.0))
    assert not touches(*early, still(square), still(square + np.array([0.0, 2.0])), 0.05, 1.0)


def test_the_robot_is_judged_on_the_corner_it_drove_round_not_on_the_shortcut():
    corner = [(0.0, 0.5), (0.97, 1.5), (0.0, 2.5)]  # out to 3 cm from the square's left side and back
    assert touches(*drove(*corner), still(SQUARE), still(SQUARE), 0.05, 1.0)
    assert not touches(*drove(corner[0], corner[2]), still(SQUARE), still(SQUARE), 0.05, 1.0)  # the chord misses


def test_a_wall_anywhere_along_the_drive_is_a_collision():
    from shapely.geometry import box

    wall = box(1.0, 0.0, 1.01, 4.0)
    assert touches(*drove((0.0, 2.0), (2.0, 2.0)), still(), still(), 0.05, 1.0, walls=wall)
    assert not touches(*drove((0.0, 2.0), (2.0, 2.0)), still(), still(), 0.05, 1.0)


def test_a_collision_only_a_turn_within_the_frame_made_is_told_apart_from_one_the_plan_could_see():
    robot = drove((2.5, 1.5), (2.5, 1.5))  # standing 0.5 m right of the square all the frame
    moved = still(SQUARE + np.array([1.0, 0.0]))
    seen_coming = still(SQUARE, velocities=[(1.0, 0.0)])  # it was already moving there: the plan saw it
    assert touches(*robot, seen_coming, moved, 0.05, 1.0)
    assert not free_had_they_coasted(*robot, seen_coming, 0.05, 1.0)
    turned = still(SQUARE, velocities=[(0.0, 1.0)])  # it was moving up, away, and turned right within the frame
    assert touches(*robot, turned, moved, 0.05, 1.0)
    assert free_had_they_coasted(*robot, turned, 0.05, 1.0)
    disc = still(discs=[((1.0, 1.5), 0.2)], disc_velocities=[(0.0, -1.0)])  # a disc turned the same way
    assert touches(*robot, disc, still(discs=[((3.0, 1.5), 0.2)]), 0.05, 1.0)
    assert free_had_they_coasted(*robot, disc, 0.05, 1.0)


def test_coasting_movers_land_where_the_sim_moves_them_when_no_velocity_changes():
    settings = closed_loop.LoopSettings()
    sim = closed_loop.make_world("random", 3, "bounce", settings).sim
    before = Movers.of(sim)
    sim.step(0.1)  # short enough that nothing reaches the limits
    after, coasted = Movers.of(sim), before.coasted(0.1)
    assert np.abs(before.velocities).max() > 0  # some do move
    for a, b in zip(after.polygons, coasted.polygons):
        np.testing.assert_allclose(a, b, atol=1e-12)
    np.testing.assert_allclose(after.centres, coasted.centres, atol=1e-12)


def test_a_drive_past_the_end_of_its_route_stands_there_for_the_rest_of_the_frame():
    times, points, rest = closed_loop.drive(np.array([[0.0, 0.0], [1.0, 0.0]]), speed=0.5, duration=4.0)
    np.testing.assert_allclose(times, [0.0, 2.0, 4.0])
    np.testing.assert_allclose(points, [[0.0, 0.0], [1.0, 0.0], [1.0, 0.0]])
    np.testing.assert_allclose(rest, [[1.0, 0.0]])


def test_the_peers_plan_the_exact_path_and_the_swept_one_keeps_off_where_an_obstacle_is_going():
    from sepso_planner.engine.scene import Bounds, Obstacle, Scene

    box = Obstacle("box", ((1.5, 0.5), (2.5, 0.5), (2.5, 1.0), (1.5, 1.0)), velocity=(0.0, 0.5))  # moving up
    scene = Scene((box,), Bounds(0.0, 0.0, 4.0, 4.0), 0.05)
    snapshot = GraphPeer().plan(scene, (0.5, 1.5), (3.5, 1.5))
    assert snapshot.ok and snapshot.length == pytest.approx(3.0)  # it passes above the box as it is now
    swept = GraphPeer(horizon=2.0).plan(scene, (0.5, 1.5), (3.5, 1.5))  # the box will be at y 1.5-2.0
    assert swept.ok and swept.length > 3.0
    assert GraphPeer().plan(scene, (2.0, 0.7), (3.5, 1.5)).status == PlanStatus.START_IN_COLLISION


def test_a_short_episode_reports_its_figures():
    settings = closed_loop.LoopSettings(max_frames=3)
    planner = closed_loop.make_planner("sepso", "cpu", False, settings)
    episode = closed_loop.run_episode(planner, closed_loop.make_world("random", 1, "random", settings), 1, settings)
    assert episode.frames <= 3 and len(episode.plan_ms) == episode.frames
    row = closed_loop.summarise("random", "random", "sepso", [episode], [1])
    assert {"world", "mode", "planner", "seeds", "arrival_rate", "collisions", "collisions_after_turn",
            "mean_time_to_goal_s", "mean_plan_ms"} <= set(row)
    assert row["collisions_after_turn"] <= row["collisions"]
    assert row["arrival_times_s"] == ({"1": episode.time_s} if episode.arrived else {})


def test_a_slow_planner_pays_for_its_slowness():
    class Slow:  # the straight line, announced as taking the whole frame
        def reset(self, seed=None):
            pass

        def plan(self, scene, start, goal):
            from sepso_planner.engine.status import PlanResult

            return PlanResult(PlanStatus.OK, waypoints=np.array([start, goal]), collision_free=True, elapsed_s=10.0)

    settings = closed_loop.LoopSettings(max_frames=2, time_scale=1.0)
    world = closed_loop.make_world("random", 1, "bounce", settings)
    episode = closed_loop.run_episode(Slow(), world, 1, settings)
    step = settings.speed * settings.dt
    assert episode.travelled_m == pytest.approx(step)  # a frame behind: the first frame it stood, planning
    instant = closed_loop.run_episode(Slow(), closed_loop.make_world("random", 1, "bounce", settings), 1,
                                      closed_loop.replace(settings, time_scale=0.0))
    assert instant.travelled_m == pytest.approx(2 * step)


def test_a_map_episode_drives_the_node_engine_between_walls_and_movers():
    settings = closed_loop.replace(closed_loop.MAP_LOOP, max_frames=4)
    world = closed_loop.make_world("depot", 1000, "bounce", settings)
    assert world.walls is not None and len(world.sim.discs()) == 5 and len(world.sim.obstacles()) == 5
    assert np.linalg.norm(world.goal - world.start) >= 10.0
    planner = closed_loop.make_planner("sepso_prediction", "cpu", False, settings, world="depot")
    assert planner.config.grid_capacity and planner.config.waypoints == 16 and planner.config.predicts
    episode = closed_loop.run_episode(planner, world, 1000, settings)
    assert episode.frames == 4 and not episode.collided and episode.travelled_m > 0


def test_the_crowd_mode_has_sixteen_movers():
    world = closed_loop.make_world("random", 3, "crowd", closed_loop.LoopSettings())
    assert sum(o.velocity != (0.0, 0.0) for o in world.sim.obstacles()) == 16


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


def test_without_a_plan_the_robot_keeps_its_last_route_only_while_nothing_it_sees_blocks_it_else_backs_off():
    from types import SimpleNamespace

    from shapely.geometry import box

    failing = SimpleNamespace(plan=lambda *_: SimpleNamespace(collision_free=False, elapsed_s=0.002,
                                                              status=PlanStatus.NO_COLLISION_FREE_PATH))
    robot, s = np.array([0.5, 0.5]), closed_loop.LoopSettings()
    clear = np.array([robot, [0.5, 3.5], [3.5, 3.5]])  # up the left side, past the square's 0.08 m inflation
    through = np.array([robot, [3.5, 3.5]])  # the diagonal crosses the square
    kept, planned, ms = closed_loop.next_route(failing, square_scene(), robot, np.array([3.5, 3.5]), clear, s)
    assert kept is clear and not planned and ms == pytest.approx(2.0)
    back, _, _ = closed_loop.next_route(failing, square_scene(), robot, np.array([3.5, 3.5]), through, s)
    np.testing.assert_allclose(back, [robot, robot - s.speed * s.dt / np.sqrt(2)])  # away from the box's corner
    grazing = np.array([robot, [0.95, 0.5], [0.95, 3.5]])  # 5 cm from the square: inside its 8 cm radius
    np.testing.assert_allclose(closed_loop.held_route(square_scene(), robot, grazing, 0.1),
                               [robot, robot - 0.1 / np.sqrt(2)])
    wall = box(0.0, 0.0, 0.45, 4.0)  # on a map, a wall nearer than the box: it backs away from the wall
    np.testing.assert_allclose(closed_loop.held_route(square_scene(), robot, grazing, 0.1, wall), [robot, [0.6, 0.5]])


def test_with_prediction_the_closed_loop_planner_sees_moving_obstacles():
    planner = closed_loop.make_planner("sepso_prediction", "cpu", False)
    assert planner.config.predicts and planner.config.robot_speed == closed_loop.LoopSettings.speed


def test_the_command_line_sets_the_prediction_and_the_time_budget_of_sepso():
    args = closed_loop.parse_args(["--spread", "0.02", "--time-budget", "0.1", "--weight", "3", "--near", "0.5",
                                   "--turn-speed", "0.1"])
    settings = closed_loop.world_settings("random", args)
    cfg = closed_loop.make_planner("sepso_prediction", "cpu", False, settings).config
    assert (cfg.prediction_spread, cfg.time_budget_s, cfg.prediction_horizon_s) == (0.02, 0.1, settings.horizon)
    assert (cfg.prediction_weight, cfg.prediction_near_s) == (3.0, 0.5)
    assert (cfg.prediction_turn_speed, cfg.prediction_replan_s) == (0.1, settings.dt)
    depot = closed_loop.make_planner("sepso_prediction", "cpu", False, closed_loop.world_settings("depot", args), "depot")
    assert (depot.config.prediction_weight, depot.config.prediction_near_s) == (3.0, 0.5)
    assert (depot.config.prediction_turn_speed, depot.config.prediction_replan_s) == (0.1, closed_loop.MAP_LOOP.dt)
    for bad in (["--time-budget", "-1"], ["--weight", "-1"], ["--near", "-1"], ["--turn-speed", "-1"]):
        with pytest.raises(SystemExit):
            closed_loop.parse_args(bad)


def test_each_world_keeps_its_own_spread_and_turn_speed_unless_the_command_line_sets_them():
    defaults = closed_loop.parse_args([])
    assert closed_loop.world_settings("random", defaults).spread == 0.02
    assert closed_loop.world_settings("depot", defaults).spread == 0.05
    assert closed_loop.world_settings("random", defaults).turn_speed == 0.1  # two thirds of the fastest mover
    assert closed_loop.world_settings("depot", defaults).turn_speed == 0.33
    assert closed_loop.world_settings("depot", closed_loop.parse_args(["--spread", "0"])).spread == 0.0


def test_the_benchmark_prints_and_writes_both_settings(tmp_path, capsys):
    out = tmp_path / "closed_loop.json"
    argv = ["--seeds", "1", "--first-seed", "1000", "--modes", "bounce", "--max-frames", "2", "--no-compile",
            "--json", str(out)]
    assert closed_loop.main(argv) == 0
    rows = json.loads(out.read_text())
    assert [(r["world"], r["mode"], r["planner"]) for r in rows] == [("random", "bounce", "sepso"),
                                                                    ("random", "bounce", "sepso_prediction")]
    assert rows[0]["first_seed"] == 1000 and rows[0]["common_seeds"] <= 1
    assert "arrived" in capsys.readouterr().out


@pytest.mark.parametrize("start, end", [((0.5, 1.5), (2.5, 1.5)), ((0.5, 0.93), (2.5, 0.93)), ((0.5, 0.5), (2.5, 0.5)),
                                        ((2.04, 0.5), (2.04, 2.5)), ((1.2, 1.2), (1.8, 1.8))])
def test_the_disc_check_agrees_with_the_engine_on_still_obstacles(start, end):
    radius = 0.05
    shapely_says = touches(*drove(start, end), still(SQUARE), still(SQUARE), radius, 1.0)
    tensors = square_scene(radius).to_tensors(16, "cpu", torch.float64)
    engine_says = bool(contact_count(torch.tensor([[start, end]], dtype=torch.float64), tensors.edges, radius)[0] > 0)
    assert shapely_says == engine_says


def test_the_crowd_gets_an_engine_its_edges_fit_and_the_others_share_one():
    settings = closed_loop.replace(closed_loop.LoopSettings(), max_frames=1)
    args = closed_loop.parse_args(["--no-compile", "--device", "cpu"])
    planners = closed_loop.planners_by_mode("sepso", "random", ["bounce", "random", "crowd"], settings, args)
    assert planners["bounce"] is planners["random"] and planners["crowd"].config.edge_capacity == 128
    crowd = closed_loop.make_world("random", 5, "crowd", settings)
    assert closed_loop.run_episode(planners["crowd"], crowd, 5, settings).frames == 1
