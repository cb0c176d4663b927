#!/usr/bin/env python3
"""Closed loop: does a robot that follows the latest plan reach the goal without touching a moving obstacle?

Each episode is a seeded world run frame by frame: the planner plans from
the robot's position to the (fixed) goal on the current obstacles, and the
robot drives ``speed · dt`` along routes, corners included, while the
obstacles move for ``dt``.  Planning takes time: for the measured plan time
(times ``--time-scale``) the robot keeps driving its previous route, then
joins the new plan where the plan would have it by then.  Worlds:
``random`` (``random_scenario``: moving and static obstacles in a 3.66 m
square, a free start and goal) and the maps ``depot`` and ``warehouse``
(``make_map_scenario``: the map's walls, 10 or 20 moving boxes and walkers,
a start and goal at least 10 m apart, all drawn from the episode's seed;
SEPSO is the node's map engine).  The judge (:mod:`benchlib.loop_judge`)
is exact: the robot disc against the walls anywhere on the polyline it
drove, and against each moving obstacle over the whole frame, both moving
at constant velocity; a collision that only a velocity change within its
frame made (unseen by the plan) is counted apart as well.  Motion modes:
constant velocity with bouncing, random velocity changes, and a crowd of
16 moving obstacles changing velocity.  Planners, on the same seeds: SEPSO without and with the
moving-obstacle prediction term, and the exact visibility graph on each
snapshot (``vg``) and on obstacles swept over the horizon (``vg_swept``).
The robot's recoveries for a frame without a collision-free plan, in the
spirit of Nav2's: an occupied goal sends it to the free point nearest the
goal (a staging point, planned to like the goal); a start inside the
inflated margin backs it straight away from the nearest obstacle;
otherwise it keeps what is left of its last plan, unless an obstacle it sees now
lies on it: then it backs away from the nearest obstacle.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass, replace

import numpy as np
from shapely.geometry import LineString, Point, Polygon
from shapely.ops import nearest_points

from sepso_planner.demo.shapely_check import occupied_cells
from sepso_planner.engine import hyperparams
from sepso_planner.engine.config import PlannerConfig
from sepso_planner.engine.planner import Planner
from sepso_planner.engine.scene import Scene
from sepso_planner.engine.status import PlanStatus
from sepso_sim import scenario as scenario_io
from sepso_sim.dynamic_scene import DynamicScene
from sepso_sim.follow import driven_along, remaining_after
from sepso_sim.map_scene import make_map_scenario
from sepso_sim.random_scene import random_scenario

from benchlib.cli import add_run_args, apply_threads, write_json
from benchlib.graph_peers import GraphPeer
from benchlib.loop_judge import Movers, free_had_they_coasted, touches
from benchlib.map_engine import node_engine, warmed

# mode: (velocity changes per second and obstacle, moving obstacles of a random world; a map has its own)
MODES = {"bounce": (0.0, 6), "random": (0.2, 6), "crowd": (0.2, 16)}
PEERS = ("vg", "vg_swept")  # the visibility graph on each snapshot, and on obstacles swept over the horizon
PLANNERS = ("sepso", "sepso_prediction", *PEERS)
MAP_MOVERS = {"depot": 10, "warehouse": 20}  # moving boxes and walkers per map episode, as the shipped scenarios
WORLDS = ("random", *MAP_MOVERS)


@dataclass(frozen=True)
class LoopSettings:
    """The robot and the episode: speed m/s, disc radius m, frame dt s, limits."""

    speed: float = 0.3
    obstacle_speed: float = 0.15  # fastest obstacle, m/s (half the robot's: dodging matters)
    radius: float = 0.05
    margin: float = 0.03  # the planner inflates obstacles by radius + margin
    dt: float = 0.5
    max_frames: int = 120
    goal_tolerance: float = 0.05
    time_scale: float = 1.0  # the robot drives its old route for the plan time times this while a plan runs
    horizon: float = 4.0  # prediction horizon, seconds, when prediction is on
    # m/s: predicted clearance growth, for obstacles that change velocity.  Chosen on seeds 0-99 (bounce and
    # random, 4 s horizon): 0.02 arrived in all 200 episodes, 19.2 / 17.6 s to the goal; 0.05 in 198, 23.7 /
    # 21.2 s; 0 collided once (README).
    spread: float = 0.02
    time_budget: float = 0.0  # s: SEPSO's deadline off a map (PlannerConfig.time_budget_s; 0: AT alone)
    weight: float = PlannerConfig.prediction_weight  # α_p of the prediction penalty, metres
    # s: a predicted contact this soon counts twice (PlannerConfig.prediction_near_s).  Chosen on seeds 0-99
    # (crowd 0-49), --time-scale 0, movers standing at the horizon: 1.5 s took bounce seed 1159's and crowd
    # seed 6's collisions away (plans that kept one imminent contact, Q_p = 1, cheaper than a detour) with
    # as many collisions in all (4: velocity changes next to the robot) and times 15.6 / 16.2 / 20.2 s
    # against 15.9 / 16.1 / 19.5 s at 0 (README).
    near: float = 1.5
    # m/s: the drive until the next plan (a frame) keeps clear of where a mover turning now at up to this
    # could be (PlannerConfig.prediction_turn_speed, with prediction_replan_s = dt; 0: off).  Chosen on
    # seeds 0-99 (crowd 0-49), --time-scale 0: the world's bound, 0.15 (a new velocity is drawn up to
    # it), took the collisions from 0 / 2 / 2 (bounce / random / crowd) to 1 / 0 / 0 with 2 timeouts and
    # 16.6 / 16.6 / 21.3 s to the goal; 0.10 to 0 / 0 / 1, 15.9 / 16.5 / 20.2 s, against 15.6 / 16.2 / 20.2
    # s without (README).  On a map, the same share of its fastest mover.
    turn_speed: float = 0.1


# On a map: a faster robot among the map scenarios' movers (0.2-0.5 m/s), 5 plans a second, 200 s to arrive
# (the warehouse's longest held-out routes are 50-56 m: 100-112 s on the optimum itself).
MAP_LOOP = LoopSettings(speed=0.5, obstacle_speed=0.5, dt=0.2, max_frames=1000, spread=0.05, turn_speed=0.33)


@dataclass(frozen=True)
class World:
    """What one episode runs in: the moving scene, the robot's start and goal, the map's walls (None off a map)."""

    sim: DynamicScene
    start: np.ndarray  # (2,)
    goal: np.ndarray  # (2,)
    walls: object = None  # shapely geometry of the occupied cells and everything off the map


@dataclass
class Episode:
    arrived: bool
    collided: bool
    frames: int
    time_s: float
    travelled_m: float
    plan_ms: list
    frames_without_plan: int = 0
    after_turn: bool = False  # collided only because a mover changed velocity within the frame (loop_judge)


def make_world(world: str, seed: int, mode: str, s: LoopSettings) -> World:
    """Episode ``seed``'s world: a random scene, or a map with its movers, start and goal drawn from the seed."""
    if world == "random":
        scenario = random_scenario(seed, n_moving=MODES[mode][1], n_static=2, size_m=3.66, max_speed=s.obstacle_speed)
        walls = None
    else:
        scenario = make_map_scenario(world, MAP_MOVERS[world], seed, speed=(0.4 * s.obstacle_speed, s.obstacle_speed))
        walls = occupied_cells(scenario.grid)
    sim = DynamicScene(scenario, velocity_change_rate=MODES[mode][0], seed=seed)
    as_array = lambda p: np.array(p.position, dtype=np.float64)  # noqa: E731
    return World(sim, as_array(scenario.start), as_array(scenario.goal), walls)


def run_episode(planner, world: World, seed: int, s: LoopSettings) -> Episode:
    """One seeded episode: plan, drive along the plan, move the obstacles, judge, repeat.

    While a plan runs (its measured time times ``s.time_scale``, at most a
    frame) the robot keeps driving its previous route; then it joins the new
    plan where the plan would have it by then, and drives on along it.
    """
    sim, robot, goal = world.sim, world.start.copy(), world.goal
    planner.reset(seed)  # each episode replays alone, whatever ran before it
    travelled, plan_ms, route, unplanned = 0.0, [], robot[None], 0
    for frame in range(s.max_frames):
        scene = sim.planning_scene(robot_radius=s.radius + s.margin)
        planned_route, planned, ms = next_route(planner, scene, robot, goal, route, s, world.walls)
        plan_ms.append(ms)
        unplanned += not planned
        before = Movers.of(sim)  # the scene just planned in: the same instant
        delay = min(ms / 1e3 * s.time_scale, s.dt)
        t_old, p_old, _ = drive(route, s.speed, delay)
        joined = np.vstack([p_old[-1], remaining_after(planned_route, s.speed * delay)])
        t_new, p_new, route = drive(joined, s.speed, s.dt - delay)
        times, points = np.concatenate([t_old, delay + t_new[1:]]), np.concatenate([p_old, p_new[1:]])
        sim.step(s.dt)
        collided = touches(times, points, before, Movers.of(sim), s.radius, s.dt, world.walls)
        travelled += float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum())
        robot = route[0]
        arrived = not collided and np.linalg.norm(robot - goal) <= s.goal_tolerance
        if collided or arrived:
            after_turn = collided and free_had_they_coasted(times, points, before, s.radius, s.dt, world.walls)
            return Episode(arrived, collided, frame + 1, (frame + 1) * s.dt, travelled, plan_ms, unplanned,
                           after_turn)
    return Episode(False, False, s.max_frames, s.max_frames * s.dt, travelled, plan_ms, unplanned)


def drive(route: np.ndarray, speed: float, duration: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Drive ``route`` ``(K, 2)`` at ``speed`` for ``duration`` s: point times ``(J,)``, points ``(J, 2)``, what is left.

    The points are the route's, corners included, up to where the robot
    stops; if the route ends first, the robot stands at its end until
    ``duration`` (a last point at that time).
    """
    driven = driven_along(route, speed * duration)  # (J, 2)
    times = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(driven, axis=0), axis=1))]) / speed
    if times[-1] < duration:
        driven, times = np.vstack([driven, driven[-1:]]), np.concatenate([times, [duration]])
    return np.minimum(times, duration), driven, remaining_after(route, speed * duration)


def next_route(planner, scene: Scene, robot, goal, route, s: LoopSettings, walls=None):
    """The route ``(K, 2)`` to drive this frame, whether it is a new plan to the goal, and the plan ms spent."""
    result = planner.plan(scene, robot, goal)
    ms = result.elapsed_s * 1e3
    if result.collision_free:
        return result.waypoints, True, ms
    if result.status == PlanStatus.GOAL_IN_COLLISION:
        staging = staging_point(scene, goal, scene.robot_radius + s.radius, walls)
        if staging is not None:
            detour = planner.plan(scene, robot, staging)
            ms += detour.elapsed_s * 1e3
            if detour.collision_free:
                return detour.waypoints, False, ms
    if result.status == PlanStatus.START_IN_COLLISION:
        return backing_off(scene, robot, s.speed * s.dt, walls), False, ms
    return held_route(scene, robot, route, s.speed * s.dt, walls), False, ms


def held_route(scene: Scene, robot: np.ndarray, route: np.ndarray, step: float, walls=None) -> np.ndarray:
    """What is left of the last plan ``(K, 2)`` while the obstacles seen now leave it clear; else a step back.

    A controller does not drive a path its costmap shows blocked (Nav2's
    follow-path fails and a recovery runs): the route is kept only if it is
    more than the planning radius (robot and margin) from every obstacle of
    ``scene``; otherwise the robot backs ``step`` away from the nearest
    obstacle or wall, as from a start inside the margin (waiting where it was
    left a robot pinned at the area's edge to a mover, held-out random seed
    1135).  The walls do not block the route: the plan was made clear of them.
    """
    line = LineString(route) if len(route) > 1 else Point(*route[0])
    if all(line.distance(shape) > scene.robot_radius for shape in obstacle_shapes(scene)):
        return route
    return backing_off(scene, robot, step, walls)


def obstacle_shapes(scene: Scene, walls=None) -> list:
    """The scene's polygons and discs as shapely shapes, and the walls when there are some."""
    shapes = [Polygon(o.polygon) for o in scene.obstacles]
    shapes += [Point(*d.center).buffer(d.radius, quad_segs=16) for d in scene.discs]
    return shapes + ([walls] if walls is not None else [])


def staging_point(scene: Scene, goal: np.ndarray, clearance: float, walls=None) -> np.ndarray | None:
    """The free point nearest ``goal`` on rings 0.1 m apart (up to 1 m), ``clearance`` from every obstacle and wall."""
    rings = np.arange(1, 11)[:, None] * 0.1  # (R, 1) metres
    angles = np.linspace(0.0, 2.0 * np.pi, 16, endpoint=False)[None, :]  # (1, A)
    points = goal + np.stack([rings * np.cos(angles), rings * np.sin(angles)], axis=-1).reshape(-1, 2)  # (R·A, 2)
    shapes = obstacle_shapes(scene, walls)
    for p in points:
        if scene.bounds.contains(*p) and all(Point(*p).distance(shape) > clearance for shape in shapes):
            return p
    return None


def backing_off(scene: Scene, robot: np.ndarray, step: float, walls=None) -> np.ndarray:
    """A straight route ``(2, 2)`` of length ``step`` directly away from the nearest obstacle or wall, kept in bounds."""
    here = Point(*robot)
    nearest = min(obstacle_shapes(scene, walls), key=here.distance)
    away = robot - np.array(nearest_points(nearest, here)[0].coords[0])
    norm = np.linalg.norm(away)
    target = robot + step * away / norm if norm > 0 else robot
    b = scene.bounds
    return np.vstack([robot, np.clip(target, (b.xmin, b.ymin), (b.xmax, b.ymax))])


def make_planner(name: str, device: str, compile_: bool, s: LoopSettings = LoopSettings(), world: str = "random",
                 edge_capacity: int = 64):
    """Planner ``name`` of :data:`PLANNERS` for ``world`` and the robot of ``s``.

    SEPSO off a map is the default engine, on a map the node's map engine
    (its defaults, 16 waypoints, the map's cell capacity) as ``map_rate``
    runs it; ``sepso_prediction`` adds the prediction term over
    ``s.horizon``.  The peers are :class:`GraphPeer`, ``vg_swept`` swept
    over the same horizon.
    """
    if name in PEERS:
        return GraphPeer(s.horizon if name == "vg_swept" else 0.0)
    horizon = s.horizon if name == "sepso_prediction" else 0.0
    if world != "random":
        grid = scenario_io.load(world).grid  # the capacity depends on the map's size only
        return node_engine(grid, device, compile_, prediction_horizon_s=horizon, robot_speed=s.speed,
                           prediction_spread=s.spread, prediction_weight=s.weight, prediction_near_s=s.near,
                           prediction_turn_speed=s.turn_speed, prediction_replan_s=s.dt)
    cfg = PlannerConfig(device=device, compile=compile_, edge_capacity=edge_capacity, prediction_horizon_s=horizon,
                        robot_speed=s.speed, prediction_spread=s.spread, time_budget_s=s.time_budget,
                        prediction_weight=s.weight, prediction_near_s=s.near, prediction_turn_speed=s.turn_speed,
                        prediction_replan_s=s.dt)
    return Planner(cfg, hyperparams.load(hyperparams.shipped("paper_sepso_path")))


def edge_capacity(mode: str) -> int:
    """The edge capacity a random world of ``mode`` needs: 64 for 8 obstacles, 128 for the crowd's 18."""
    return 64 if MODES[mode][1] <= 6 else 128


def warm_up(planner, world: str, s: LoopSettings, mode: str = "bounce") -> None:
    """Compile a SEPSO ``planner`` on a scene like the world's (the robot radius is compiled in); peers need none."""
    if not isinstance(planner, Planner):
        return
    if world != "random":
        warmed(planner, scenario_io.load(world).grid, s.radius + s.margin)
        return
    planner.warmup(make_world(world, 0, mode, s).sim.planning_scene(robot_radius=s.radius + s.margin))


def planners_by_mode(name: str, world: str, modes: list[str], settings: LoopSettings, args) -> dict:
    """A warmed planner ``name`` per mode, shared between the modes that need the same edge capacity."""
    built, by_mode = {}, {}
    for mode in modes:
        capacity = edge_capacity(mode) if world == "random" else 64
        if capacity not in built:
            built[capacity] = make_planner(name, args.device, not args.no_compile, settings, world, capacity)
            warm_up(built[capacity], world, settings, mode)
        by_mode[mode] = built[capacity]
    return by_mode


def summarise(world: str, mode: str, planner: str, episodes: list[Episode], seeds: list[int]) -> dict:
    arrived = [e for e in episodes if e.arrived]
    return {
        "world": world,
        "mode": mode,
        "planner": planner,
        "seeds": len(episodes),
        "first_seed": seeds[0],
        "arrival_rate": len(arrived) / len(episodes),
        "collisions": sum(e.collided for e in episodes),
        "collisions_after_turn": sum(e.after_turn for e in episodes),
        "timeouts": sum(not e.arrived and not e.collided for e in episodes),
        "mean_time_to_goal_s": float(np.mean([e.time_s for e in arrived])) if arrived else float("nan"),
        "mean_travelled_m": float(np.mean([e.travelled_m for e in arrived])) if arrived else float("nan"),
        "mean_plan_ms": float(np.mean([m for e in episodes for m in e.plan_ms])),
        "p99_plan_ms": float(np.percentile([m for e in episodes for m in e.plan_ms], 99)),
        "frames_without_plan": sum(e.frames_without_plan for e in episodes),
        "arrived_seeds": [seed for seed, e in zip(seeds, episodes) if e.arrived],
        "arrival_times_s": {str(seed): e.time_s for seed, e in zip(seeds, episodes) if e.arrived},  # to join runs
        "collided_seeds": [seed for seed, e in zip(seeds, episodes) if e.collided],
        "after_turn_seeds": [seed for seed, e in zip(seeds, episodes) if e.after_turn],
        "timed_out_seeds": [seed for seed, e in zip(seeds, episodes) if not e.arrived and not e.collided],
    }


def add_common_times(rows: list[dict], times: dict) -> None:
    """Each row's mean time to goal over the seeds on which every planner of its world and mode arrived.

    ``times`` maps ``(world, mode, planner)`` to ``{seed: time_s}`` of the arrivals.
    """
    for r in rows:
        group = [t for (w, m, _), t in times.items() if (w, m) == (r["world"], r["mode"])]
        common = set.intersection(*(set(t) for t in group))
        mine = times[(r["world"], r["mode"], r["planner"])]
        r["common_seeds"] = len(common)
        r["common_time_to_goal_s"] = float(np.mean([mine[k] for k in common])) if common else float("nan")


def format_table(rows: list[dict]) -> str:
    """The rows as a fixed-width table, then the seeds that collided or timed out."""
    head = (f"{'world':<10}{'mode':<8}{'planner':<18}{'seeds':>10}{'arrived':>9}{'collisions':>11}{'turns':>6}"
            f"{'timeouts':>9}{'time s':>8}{'common':>8}{'path m':>8}{'plan ms':>9}{'p99':>7}{'no plan':>9}")
    lines = [head, "-" * len(head)]
    for r in rows:
        seeds = f"{r['first_seed']}-{r['first_seed'] + r['seeds'] - 1}"
        lines.append(f"{r['world']:<10}{r['mode']:<8}{r['planner']:<18}{seeds:>10}{r['arrival_rate']:>9.1%}"
                     f"{r['collisions']:>11}{r['collisions_after_turn']:>6}{r['timeouts']:>9}"
                     f"{r['mean_time_to_goal_s']:>8.1f}"
                     f"{r['common_time_to_goal_s']:>8.1f}{r['mean_travelled_m']:>8.2f}"
                     f"{r['mean_plan_ms']:>9.2f}{r['p99_plan_ms']:>7.1f}{r['frames_without_plan']:>9}")
    lines.append("(turns: of the collisions, those only a velocity change within the frame made, unseen by the plan;"
                 " common: mean time to goal over the seeds on which every planner of the world and mode arrived)")
    for kind in ("collided", "after_turn", "timed_out"):
        lines += [f"{kind} seeds, {r['world']}, {r['mode']}, {r['planner']}: {r[kind + '_seeds']}"
                  for r in rows if r[kind + "_seeds"]]
    return "\n".join(lines)


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--worlds", default="random", help=f"comma-separated subset of {','.join(WORLDS)} (default random)")
    p.add_argument("--seeds", type=int, default=100, help="episodes per world, mode and planner (default 100)")
    p.add_argument("--first-seed", type=int, default=0,
                   help="seed of the first episode (default 0; the settings were chosen on 0-99, 1000 on is held out)")
    p.add_argument("--modes", default="bounce,random", help=f"comma-separated subset of {','.join(MODES)} "
                                                           "(default bounce,random)")
    p.add_argument("--planners", default="sepso,sepso_prediction",
                   help=f"comma-separated subset of {','.join(PLANNERS)} (default sepso,sepso_prediction; "
                        "the peers on the random world only)")
    p.add_argument("--horizon", type=float, default=LoopSettings.horizon,
                   help=f"prediction and sweep horizon in seconds (default {LoopSettings.horizon})")
    p.add_argument("--spread", type=float, default=None,
                   help=f"prediction clearance growth in m/s (default {LoopSettings.spread}, {MAP_LOOP.spread} on a map)")
    p.add_argument("--weight", type=float, default=LoopSettings.weight,
                   help=f"weight of the prediction penalty, metres (default {LoopSettings.weight})")
    p.add_argument("--near", type=float, default=LoopSettings.near,
                   help=f"a predicted contact within this many seconds counts twice (default {LoopSettings.near})")
    p.add_argument("--turn-speed", type=float, default=None,
                   help="movers may turn at once at up to this speed, m/s, unseen until the next plan (default "
                        f"{LoopSettings.turn_speed}, {MAP_LOOP.turn_speed} on a map: two thirds of the fastest mover; "
                        "0: off)")
    p.add_argument("--time-budget", type=float, default=LoopSettings.time_budget,
                   help="SEPSO's time budget off a map, seconds: with a free path known, a plan ends by then "
                        f"(default {LoopSettings.time_budget}: AT alone; on a map the node's default applies)")
    p.add_argument("--time-scale", type=float, default=LoopSettings.time_scale,
                   help="the robot drives its old route for the measured plan time times this while a plan runs "
                        f"(default {LoopSettings.time_scale}; 0: plans take no time; 5: a CPU 5x slower)")
    p.add_argument("--max-frames", type=int, default=0,
                   help=f"frames before an episode times out (default {LoopSettings.max_frames}, "
                        f"{MAP_LOOP.max_frames} on a map)")
    add_run_args(p)
    args = p.parse_args(argv)
    worlds, planners = args.worlds.split(","), args.planners.split(",")
    if args.seeds < 1 or args.first_seed < 0 or any(m not in MODES for m in args.modes.split(",")):
        p.error(f"--seeds must be >= 1, --first-seed >= 0 and --modes a subset of {list(MODES)}")
    if any(w not in WORLDS for w in worlds) or any(n not in PLANNERS for n in planners):
        p.error(f"--worlds must be a subset of {list(WORLDS)} and --planners of {list(PLANNERS)}")
    if worlds != ["random"] and any(n in PEERS for n in planners):
        p.error("the peers plan the random world only (on a map the visibility graph takes seconds a plan)")
    if not 0.0 < args.horizon <= 600.0 or not 0.0 <= (args.spread or 0.0) <= 100.0 or args.max_frames < 0:
        p.error("--horizon must be in (0, 600] seconds, --spread in [0, 100] m/s and --max-frames >= 1")
    if not 0.0 <= args.time_scale <= 1000.0 or not 0.0 <= args.time_budget <= 3600.0 or not 0.0 <= args.weight <= 1e6:
        p.error("--time-scale must be in [0, 1000], --time-budget in [0, 3600] seconds and --weight in [0, 1e6] m")
    if not 0.0 <= args.near <= 600.0 or not 0.0 <= (args.turn_speed or 0.0) <= 100.0:
        p.error("--near must be in [0, 600] seconds and --turn-speed in [0, 100] m/s")
    return args


def world_settings(world: str, args) -> LoopSettings:
    """The robot and episode of ``world`` (``MAP_LOOP`` on a map), with the command line's changes."""
    base = LoopSettings() if world == "random" else MAP_LOOP
    spread = base.spread if args.spread is None else args.spread
    turn_speed = base.turn_speed if args.turn_speed is None else args.turn_speed
    return replace(base, horizon=args.horizon, spread=spread, time_scale=args.time_scale, time_budget=args.time_budget,
                   weight=args.weight, near=args.near, turn_speed=turn_speed,
                   max_frames=args.max_frames or base.max_frames)


def main(argv=None) -> int:
    args = parse_args(argv)
    apply_threads(args)
    seeds = list(range(args.first_seed, args.first_seed + args.seeds))
    rows, times = [], {}
    for world in args.worlds.split(","):
        settings = world_settings(world, args)
        for name in args.planners.split(","):
            planners = planners_by_mode(name, world, args.modes.split(","), settings, args)
            for mode, planner in planners.items():
                episodes = [run_episode(planner, make_world(world, seed, mode, settings), seed, settings)
                            for seed in seeds]
                rows.append(summarise(world, mode, name, episodes, seeds))
                times[(world, mode, name)] = {k: e.time_s for k, e in zip(seeds, episodes) if e.arrived}
                print(f"  {world}, {mode}, {name}: done", file=sys.stderr, flush=True)
    add_common_times(rows, times)
    print(format_table(rows))
    write_json(rows, args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
