"""The planner answers each frame with a collision-free path, a clear status, and repeatable results."""

import itertools
import math
from types import SimpleNamespace

import numpy as np
import pytest
import torch
from shapely.geometry import LineString, Polygon

from sepso_planner.engine import hyperparams
from sepso_planner.engine.config import PlannerConfig
from sepso_planner.engine import planner as planner_module
from sepso_planner.engine.exported import ExportOnFirstCall
from sepso_planner.engine.planner import Planner, compiled_fields
from sepso_planner.engine.scene import Bounds, Obstacle, Scene
from sepso_planner.engine.status import PlanStatus, StopReason
from sepso_sim import scenario as scenario_io

BOUNDS = Bounds(0.0, 0.0, 4.0, 4.0)
WALL = Obstacle("wall", ((1.8, 0.0), (2.2, 0.0), (2.2, 3.0), (1.8, 3.0)))  # gap at the top
U_CUP = Obstacle(
    "cup", ((1.0, 1.0), (3.0, 1.0), (3.0, 2.4), (2.6, 2.4), (2.6, 1.4), (1.4, 1.4), (1.4, 2.4), (1.0, 2.4))
)
BOX = Obstacle("box", ((1.6, 1.6), (2.4, 1.6), (2.4, 2.4), (1.6, 2.4)))
SMALL = PlannerConfig(groups=8, particles=24, waypoints=6, compile=False, device="cpu", seed=3)


def paper_hyper():
    return hyperparams.load(hyperparams.shipped("paper_sepso_path"))


def planner(config=SMALL):
    return Planner(config, paper_hyper())


def truly_collides(waypoints, obstacles, radius):
    """Shapely's answer, independent of the engine: does the path come within ``radius`` of an obstacle?"""
    line = LineString(waypoints)
    return any(line.distance(Polygon(o.polygon)) <= radius for o in obstacles)


def test_open_map_gives_a_nearly_straight_path_between_start_and_goal():
    result = planner().plan(Scene((), BOUNDS), (0.5, 0.5), (3.5, 3.5))
    assert result.status == PlanStatus.OK and result.ok and result.collision_free
    np.testing.assert_allclose(result.waypoints[0], (0.5, 0.5))
    np.testing.assert_allclose(result.waypoints[-1], (3.5, 3.5))
    assert result.waypoints.shape == (SMALL.waypoints + 2, 2)
    assert result.length == pytest.approx(3.0 * math.sqrt(2.0), rel=0.01)


@pytest.mark.parametrize("obstacle", [WALL, U_CUP], ids=["wall", "u_cup"])
def test_path_around_an_obstacle_is_free_by_an_independent_check(obstacle):
    scene = Scene((obstacle,), BOUNDS, robot_radius=0.05)
    start, goal = ((1.0, 0.5), (3.0, 0.5)) if obstacle is WALL else ((2.0, 1.8), (2.0, 0.5))  # out of the cup
    result = planner().plan(scene, start, goal)
    assert result.status == PlanStatus.OK
    assert not truly_collides(result.waypoints, scene.obstacles, 0.05)
    assert result.length == pytest.approx(np.linalg.norm(np.diff(result.waypoints, axis=0), axis=1).sum())


def test_no_way_through_returns_a_best_effort_path_flagged_as_colliding():
    barrier = Obstacle("barrier", ((1.8, -1.0), (2.2, -1.0), (2.2, 5.0), (1.8, 5.0)))
    result = planner().plan(Scene((barrier,), BOUNDS), (0.5, 2.0), (3.5, 2.0))
    assert result.status == PlanStatus.NO_COLLISION_FREE_PATH and not result.ok
    assert not result.collision_free and result.waypoints.shape == (SMALL.waypoints + 2, 2)
    assert "no collision-free path" in result.message


@pytest.mark.parametrize(
    "start, goal, status",
    [
        ((2.0, 1.5), (3.5, 3.5), PlanStatus.START_IN_COLLISION),
        ((0.5, 0.5), (2.0, 2.0), PlanStatus.GOAL_IN_COLLISION),
        ((0.5, 0.5), (1.77, 1.0), PlanStatus.GOAL_IN_COLLISION),  # 3 cm from the wall, radius 5 cm
        ((0.5, 0.5), (4.5, 3.5), PlanStatus.OUT_OF_BOUNDS),
        ((-0.1, 0.5), (3.5, 3.5), PlanStatus.OUT_OF_BOUNDS),
        ((0.5, math.nan), (3.5, 3.5), PlanStatus.OUT_OF_BOUNDS),
        ((0.5, 0.5), (math.inf, 3.5), PlanStatus.OUT_OF_BOUNDS),
    ],
)
def test_bad_requests_are_reported_on_the_status_not_raised(start, goal, status):
    result = planner().plan(Scene((WALL,), BOUNDS, robot_radius=0.05), start, goal)
    assert result.status == status and not result.ok
    assert result.waypoints.shape == (0, 2) and result.message


def test_same_seed_same_paths_and_reset_repeats_the_first_answer():
    scene = Scene((WALL,), BOUNDS, 0.05)
    a, b = planner(), planner()
    first = [a.plan(scene, (1.0, 0.5), (3.0, 0.5 + 0.1 * k)) for k in range(3)]
    second = [b.plan(scene, (1.0, 0.5), (3.0, 0.5 + 0.1 * k)) for k in range(3)]
    for x, y in zip(first, second):
        np.testing.assert_array_equal(x.waypoints, y.waypoints)
        assert x.iterations == y.iterations


def test_auto_truncation_stops_early_and_only_on_a_free_path():
    scene = Scene((BOX,), BOUNDS, 0.05)
    on = planner(SMALL.with_changes(use_at=True)).plan(scene, (0.5, 0.5), (3.5, 3.5))
    off = planner(SMALL.with_changes(use_at=False)).plan(scene, (0.5, 0.5), (3.5, 3.5))
    assert on.truncated and on.collision_free and on.iterations < SMALL.with_changes(use_at=True).iteration_budget
    assert on.stop_reason == StopReason.AUTO_TRUNCATION
    assert not off.truncated and off.iterations == SMALL.with_changes(use_at=False).iteration_budget
    assert off.stop_reason == StopReason.MAX_ITERATIONS


def test_a_spent_time_budget_stops_at_the_first_free_path_and_never_before_one():
    """A budget already spent when the search starts reduces the deadline to "stop once a free path is known"."""
    scene = Scene((U_CUP,), BOUNDS, 0.05)
    start, goal = (2.0, 1.8), (2.0, 0.5)  # out of the cup: hard for the first iterations
    at_only = planner().plan(scene, start, goal)
    spent = planner(SMALL.with_changes(time_budget_s=1e-9)).plan(scene, start, goal)
    assert at_only.stop_reason == StopReason.AUTO_TRUNCATION
    assert spent.stop_reason == StopReason.TIME_BUDGET and spent.truncated
    assert spent.collision_free and not truly_collides(spent.waypoints, scene.obstacles, 0.05)
    assert 1 < spent.iterations < at_only.iterations  # no free path in the first iteration: it went on


def test_a_time_budget_without_a_free_path_runs_to_the_iteration_budget():
    barrier = Obstacle("barrier", ((1.8, -1.0), (2.2, -1.0), (2.2, 5.0), (1.8, 5.0)))
    result = planner(SMALL.with_changes(time_budget_s=1e-9)).plan(Scene((barrier,), BOUNDS), (0.5, 2.0), (3.5, 2.0))
    assert result.stop_reason == StopReason.MAX_ITERATIONS and not result.truncated
    assert result.iterations == SMALL.iteration_budget


def test_a_time_budget_leaves_room_for_the_finish_it_timed_on_the_last_plan(monkeypatch):
    """On a clock that ticks 1 ms per reading, every plan after the first ends within its 12 ms."""
    ticks = itertools.count()
    monkeypatch.setattr(planner_module, "time", SimpleNamespace(perf_counter=lambda: next(ticks) * 1e-3))
    p = planner(SMALL.with_changes(use_at=False, time_budget_s=0.012))
    results = [p.plan(Scene((WALL,), BOUNDS, 0.05), (1.0, 0.5), (3.0, 0.5)) for _ in range(3)]
    assert all(r.stop_reason == StopReason.TIME_BUDGET and r.collision_free for r in results)
    assert results[0].elapsed_s > 0.012  # nothing timed yet: the finish overruns
    assert all(r.elapsed_s <= 0.012 + 1e-9 for r in results[1:])


def test_a_time_budget_that_is_never_reached_changes_nothing():
    scene = Scene((U_CUP,), BOUNDS, 0.05)
    plain = planner().plan(scene, (2.0, 1.8), (2.0, 0.5))
    roomy = planner(SMALL.with_changes(time_budget_s=3600.0)).plan(scene, (2.0, 1.8), (2.0, 0.5))
    np.testing.assert_array_equal(plain.waypoints, roomy.waypoints)
    assert (plain.iterations, plain.stop_reason) == (roomy.iterations, roomy.stop_reason)


def test_priori_initialisation_makes_the_next_frame_cheaper():
    """With PI the previous path seeds the swarm, so a slightly changed frame needs fewer iterations."""
    scene = Scene((WALL,), BOUNDS, 0.05)
    totals = {}
    for use_pi in (True, False):
        p = planner(SMALL.with_changes(use_pi=use_pi))
        results = [p.plan(scene, (1.0, 0.5 + 0.02 * k), (3.0, 0.5)) for k in range(8)]
        assert all(r.collision_free for r in results)
        totals[use_pi] = sum(r.iterations for r in results[1:])
    assert totals[True] < totals[False]


def test_polishing_shortens_the_raw_answer_and_keeps_it_free():
    scene = Scene((WALL,), BOUNDS, 0.05)
    raw = planner(SMALL.with_changes(shortcut=False)).plan(scene, (1.0, 0.5), (3.0, 0.5))
    polished = planner().plan(scene, (1.0, 0.5), (3.0, 0.5))
    assert raw.collision_free and polished.collision_free
    assert not truly_collides(polished.waypoints, scene.obstacles, 0.05)
    assert polished.length < raw.length


def test_a_polygon_with_twin_vertices_blocks_only_itself():
    """A unit square with a vertex 1e-15 m from another once refused every start as START_IN_COLLISION."""
    square = Obstacle("sq", ((1.0, 1.0), (2.0, 1.0), (2.0, 2.0), (2.0, 2.0 + 1e-15), (1.0, 2.0)))
    scene = Scene((square,), Bounds(0.0, 0.0, 9.0, 9.0))
    result = planner().plan(scene, (8.0, 8.0), (8.0, 0.5))
    assert result.status == PlanStatus.OK and result.collision_free


def test_a_plan_in_separate_memory_leaves_the_stream_as_it_was():
    scene = Scene((WALL,), BOUNDS)
    alone, disturbed = planner(), planner()
    for p in (alone, disturbed):
        p.plan(scene, (0.5, 0.5), (3.7, 0.5))
    with disturbed.separate_memory():
        other = disturbed.plan(scene, (3.5, 3.5), (0.5, 3.5))
    assert other.status == PlanStatus.OK and other.waypoints[0].tolist() == [3.5, 3.5]
    assert np.array_equal(alone.plan(scene, (0.5, 0.6), (3.7, 0.5)).waypoints,
                          disturbed.plan(scene, (0.5, 0.6), (3.7, 0.5)).waypoints)


def test_blocked_points_are_those_in_an_obstacle_out_of_bounds_or_not_finite():
    scene = Scene((WALL,), BOUNDS, 0.1)
    points = [(2.0, 1.0), (1.75, 1.0), (1.65, 1.0), (5.0, 1.0), (math.nan, 1.0), (0.5, 0.5)]
    assert planner().blocked(scene, points).tolist() == [True, True, False, True, True, False]


def test_the_nearest_free_point_within_a_tolerance_replaces_a_blocked_goal():
    scene, p = Scene((BOX,), BOUNDS), planner()
    assert p.nearest_free(scene, (0.5, 0.5), 0.0).tolist() == [0.5, 0.5]  # free: itself
    assert p.nearest_free(scene, (2.0, 2.0), 0.2) is None  # the box's centre is 0.4 m from its sides
    found = p.nearest_free(scene, (2.0, 2.0), 0.6)
    assert 0.4 < math.dist(found, (2.0, 2.0)) <= 0.6 and not p.blocked(scene, [found])[0]


def test_warmup_runs_the_iteration_even_where_its_usual_start_and_goal_are_blocked():
    """Else the first real plan compiles the iteration: 0.6-0.8 s on the paper's frame 0."""
    calls = []

    def counting(*args):
        calls.append(1)
        return planner_module.tensor_iteration(*args)

    covers = Obstacle("covers", ((0.5, 0.5), (3.5, 0.5), (3.5, 1.5), (0.5, 1.5)))  # (1, 1) is inside
    opposite = Obstacle("opposite", ((2.5, 2.5), (3.5, 2.5), (3.5, 3.5), (2.5, 3.5)))  # and so is (3, 3)
    scene = Scene((covers, opposite), BOUNDS)
    p = Planner(SMALL, paper_hyper(), iteration=counting)
    start, goal = p.warmup_pair(scene)
    assert not p.blocked(scene, [start, goal]).any() and math.dist(start, goal) > 2.0
    p.warmup(scene)
    assert calls, "the warm-up plan was refused before its first iteration"
    cold = Planner(SMALL, paper_hyper())  # the warm-up leaves the random stream where it was
    assert p.plan(scene, start, goal).length == cold.plan(scene, start, goal).length


def test_hyper_parameters_with_the_wrong_group_count_are_refused():
    with pytest.raises(ValueError, match="8 groups but the planner is configured for 4"):
        Planner(SMALL.with_changes(groups=4), paper_hyper())


def compiled_variants(p: Planner) -> list[int]:
    """How many packages each of a planner's compiled functions holds (one per signature it met)."""
    return [len(f.variants) for f in p.functions if isinstance(f, ExportOnFirstCall)]


def test_compiled_plans_do_not_recompile_when_the_obstacle_count_changes():
    cfg = PlannerConfig(groups=8, particles=16, waypoints=4, compile=True, device="cpu", edge_capacity=32, refine_rounds=1)
    p = planner(cfg)
    p.warmup(Scene((WALL,), BOUNDS))
    assert compiled_variants(p) == [1] * len(compiled_fields(p.device))
    for obstacles in [(WALL, U_CUP), (BOX,), (WALL, BOX)]:
        result = p.plan(Scene(obstacles, BOUNDS), (0.5, 0.5), (3.7, 0.5))
        assert result.iterations > 0
    assert compiled_variants(p) == [1] * len(compiled_fields(p.device))


def test_penalty_and_prediction_values_change_without_a_recompile():
    """alpha, beta and the prediction's numbers reach the compiled step as tensors (the radius does not: see _scalar)."""
    moving = Obstacle("wall", WALL.polygon, (0.05, 0.0))
    cfg = PlannerConfig(groups=8, particles=16, waypoints=4, compile=True, device="cpu", edge_capacity=32,
                        refine_rounds=1, prediction_horizon_s=2.0)
    p = planner(cfg)
    p.warmup(Scene((moving,), BOUNDS))
    changes = [dict(alpha=0.5), dict(beta=3.0), dict(prediction_weight=0.7), dict(robot_speed=0.5),
               dict(prediction_horizon_s=3.0), dict(prediction_spread=0.1)]
    for change in changes:
        p.config = p.config.with_changes(**change)
        assert p.plan(Scene((moving,), BOUNDS), (0.5, 0.5), (3.7, 0.5)).iterations > 0
    assert compiled_variants(p) == [1] * len(compiled_fields(p.device))


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs CUDA")
def test_cuda_gives_a_free_path_too():
    result = planner(SMALL.with_changes(device="cuda")).plan(Scene((WALL,), BOUNDS, 0.05), (1.0, 0.5), (3.0, 0.5))
    assert result.status == PlanStatus.OK


def test_auto_device_is_cpu_without_cuda():
    expected = "cuda" if torch.cuda.is_available() else "cpu"
    assert PlannerConfig(device="auto").torch_device().type == expected


@pytest.mark.parametrize(
    "changes, field", [({"groups": 0}, "groups"), ({"gamma": 1.5}, "gamma"), ({"device": "tpu"}, "device"), ({"delta": math.nan}, "delta"),
     ({"refine_rounds": -1}, "refine_rounds")]
)
def test_bad_configuration_is_refused_naming_the_field(changes, field):
    with pytest.raises(ValueError, match=field):
        PlannerConfig(**changes)


def test_reset_with_a_seed_replays_a_plan_exactly():
    scene = Scene((Obstacle("box", [(1.5, 1.5), (2.5, 1.5), (2.5, 2.5), (1.5, 2.5)]),), Bounds(0, 0, 4, 4))
    planner = Planner(PlannerConfig(particles=20, compile=False), hyperparams.load(hyperparams.shipped("paper_sepso_path")))
    planner.reset(7)
    first = planner.plan(scene, (0.5, 0.5), (3.5, 3.5)).waypoints
    planner.plan(scene, (0.5, 0.6), (3.5, 3.5))
    planner.reset(7)
    np.testing.assert_array_equal(planner.plan(scene, (0.5, 0.5), (3.5, 3.5)).waypoints, first)


def test_waypoints_stay_inside_the_float64_bounds_so_the_robot_can_plan_from_them():
    # A wall leaves only a gap at the map's right edge, where float32 clipping sits a hair beyond 3.66.
    bounds = Bounds(0.0, 0.0, 3.66, 3.66)
    scene = Scene((Obstacle("wall", [(0.0, 1.5), (3.5, 1.5), (3.5, 2.0), (0.0, 2.0)]),), bounds)
    planner = Planner(PlannerConfig(particles=40, compile=False, seed=1), hyperparams.load(hyperparams.shipped("paper_sepso_path")))
    result = planner.plan(scene, (3.66, 0.5), (3.66, 3.0))
    assert result.ok
    assert (result.waypoints >= bounds.lower).all() and (result.waypoints <= bounds.upper).all()
    assert planner.plan(scene, result.waypoints[3], (3.66, 3.0)).status != PlanStatus.OUT_OF_BOUNDS


def test_a_plan_without_a_free_path_gives_up_at_max_plan_time():
    """A goal walled in: without a limit the plan runs all its iterations; with one it answers in time."""
    from sepso_planner.engine.status import StopReason

    walls = [Obstacle(f"w{i}", p) for i, p in enumerate([
        ((2.5, 2.5), (3.9, 2.5), (3.9, 2.6), (2.5, 2.6)), ((2.5, 2.5), (2.6, 2.5), (2.6, 3.9), (2.5, 3.9)),
        ((2.5, 3.8), (3.9, 3.8), (3.9, 3.9), (2.5, 3.9)), ((3.8, 2.5), (3.9, 2.5), (3.9, 3.9), (3.8, 3.9))])]
    scene = Scene(tuple(walls), (0.0, 0.0, 4.0, 4.0), 0.0)
    hyper = hyperparams.load(hyperparams.shipped("paper_sepso_path"))
    unlimited = Planner(PlannerConfig(groups=8, particles=16, compile=False, seed=0), hyper).plan(scene, (0.5, 0.5), (3.2, 3.2))
    assert unlimited.stop_reason == StopReason.MAX_ITERATIONS and not unlimited.collision_free
    limit = 0.5 * unlimited.elapsed_s
    limited = Planner(PlannerConfig(groups=8, particles=16, compile=False, seed=0, max_plan_time_s=limit), hyper).plan(
        scene, (0.5, 0.5), (3.2, 3.2))
    assert limited.status.name == "NO_COLLISION_FREE_PATH" and limited.stop_reason == StopReason.PLAN_TIME_LIMIT
    assert limited.iterations < unlimited.iterations and limited.elapsed_s < unlimited.elapsed_s


def test_a_plan_times_its_stages_and_a_refused_request_only_its_check():
    from sepso_planner.engine.scene import Bounds, Obstacle, Scene

    scene = Scene((Obstacle("box", ((1.0, 1.0), (2.0, 1.0), (2.0, 2.0), (1.0, 2.0))),), Bounds(0.0, 0.0, 3.0, 3.0), 0.05)
    planner = Planner(PlannerConfig(particles=10, compile=False), paper_hyper())
    result = planner.plan(scene, (0.2, 0.2), (2.8, 2.8))
    assert list(result.stages) == ["check", "route", "setup", "iterations", "finish"]
    assert sum(result.stages.values()) == pytest.approx(result.elapsed_s, rel=0.05)
    assert 0 <= result.polished_from <= planner.config.groups  # the best free particle or a group's best
    refused = planner.plan(scene, (1.5, 1.5), (2.8, 2.8))
    assert list(refused.stages) == ["check"] and not refused.ok


def test_at_tested_on_the_device_every_k_iterations_stops_where_the_host_rule_does():
    # CUDA's path (at_read_every > 1), run on the CPU: same stop iteration, same reason, the same answer.
    # A loose delta stops AT while the swarm still improves, so iterations kept past the stop would show.
    from sepso_sim.frames import stepped_frames

    frames = stepped_frames(scenario_io.load("paper"), 4, step=7)
    hyper = hyperparams.load(hyperparams.shipped("paper_sepso_path"))
    for seed, (scene, start, goal) in enumerate(frames):
        answers = []
        for every in (1, 3, 8):
            cfg = PlannerConfig(compile=False, seed=seed, particles=40, delta=1.0, shortcut=False, at_read_every=every)
            answers.append(Planner(cfg, hyper).plan(scene, start, goal))
        host = answers[0]
        assert host.stop_reason == StopReason.AUTO_TRUNCATION and host.iterations < 50
        for device in answers[1:]:
            assert (device.iterations, device.stop_reason) == (host.iterations, host.stop_reason)
            np.testing.assert_array_equal(device.waypoints, host.waypoints)


def test_device_truncation_notes_the_first_iteration_the_rule_holds():
    from sepso_planner.engine.truncation import DeviceTruncation

    rng = np.random.default_rng(4)
    best = np.concatenate([5.0 - np.cumsum(rng.random(12)), np.full(25, -1.0) + rng.normal(0, 0.01, 25)])
    free = np.where(np.arange(37) < 20, np.inf, best)  # a free path only from iteration 21
    at = DeviceTruncation(window=20, delta=0.1, min_iterations=5, device=torch.device("cpu"))
    expected = None
    for k, (b, f) in enumerate(zip(best, free)):
        at.update(torch.tensor(b, dtype=torch.float32), torch.tensor(f, dtype=torch.float32))
        window = np.float32(best[max(0, k - 19): k + 1]).astype(np.float64)
        if expected is None and k + 1 >= 5 and np.float32(f) <= np.float32(b) and np.std(window) < 0.1:
            expected = k + 1
    assert expected is not None and bool(at.stopped) and int(at.stop_iteration) == expected
