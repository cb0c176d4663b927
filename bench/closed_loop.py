#!/usr/bin/env python3
"""Closed loop: does a robot that follows the latest plan reach the goal without touching a moving obstacle?

Each episode is a seeded world run frame by frame: the planner plans from
the robot's position to the (fixed) goal on the current obstacles, then the
robot drives ``speed · dt`` along that plan, corners included, while the
obstacles move for ``dt``.  Worlds: ``random`` (``random_scenario``: moving
and static obstacles in a 3.66 m square, a free start and goal) and the maps
``depot`` and ``warehouse`` (``make_map_scenario``: the map's walls, 10 or
20 moving boxes and walkers, a start and goal at least 10 m apart, all
drawn from the episode's seed; the planner is the node's map engine).  A
collision is the robot disc (``radius``) within reach of a wall anywhere
on the polyline it drove (exact distance to the occupied cells' squares),
or touching a moving obstacle at any of ``substeps`` instants inside the
frame, the robot placed along its driven polyline and the obstacles
interpolated, checked with shapely (not the engine).  Two motion modes:
constant velocity with bouncing, and random velocity changes.  Each mode
runs the planner with and without the moving-obstacle prediction term
(``prediction_horizon_s``), on the same seeds.  The robot's recoveries for
a frame without a collision-free plan, in the spirit of Nav2's: an
occupied goal sends it to the free point nearest the goal (a staging
point, planned to like the goal); a start inside the inflated margin backs
it straight away from the nearest obstacle; otherwise it keeps what is
left of its last plan.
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
from sepso_sim.follow import advance_along, driven_along, remaining_after
from sepso_sim.map_scene import make_map_scenario
from sepso_sim.random_scene import random_scenario

from benchlib.cli import add_run_args, apply_threads, write_json
from benchlib.map_engine import node_engine, warmed

MODES = {"bounce": 0.0, "random": 0.2}  # velocity changes per second and obstacle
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
    substeps: int = 10
    horizon: float = 4.0  # prediction horizon, seconds, when prediction is on
    spread: float = 0.05  # m/s: predicted clearance growth, for obstacles that change velocity


# On a map: a faster robot among the map scenarios' movers (0.2-0.5 m/s), 5 plans a second, 80 s to arrive.
MAP_LOOP = LoopSettings(speed=0.5, obstacle_speed=0.5, dt=0.2, max_frames=400)


@dataclass(frozen=True)
class World:
    """What one episode runs in: the moving scene, the robot's start and goal, the map's walls (None off a map)."""

    sim: DynamicScene
    start: np.ndarray  # (2,)
    goal: np.ndarray  # (2,)
    walls: object = None  # shapely geometry of the occupied cells and everything off the map


@dataclass(frozen=True)
class Movers:
    """The moving things at one instant: polygons, and discs as centres ``(K, 2)`` and radii ``(K,)``."""

    polygons: list
    centres: np.ndarray
    radii: np.ndarray

    @classmethod
    def of(cls, sim: DynamicScene) -> "Movers":
        discs = sim.disc_states()
        return cls([np.array(polygon) for _, polygon, _, _ in sim.obstacle_states()],  # translated, no re-check
                   np.array([c for _, c, _, _, _ in discs], dtype=np.float64).reshape(-1, 2),
                   np.array([r for _, _, r, _, _ in discs], dtype=np.float64))


@dataclass
class Episode:
    arrived: bool
    collided: bool
    frames: int
    time_s: float
    travelled_m: float
    plan_ms: list
    frames_without_plan: int = 0


def make_world(world: str, seed: int, mode: str, s: LoopSettings) -> World:
    """Episode ``seed``'s world: a random scene, or a map with its movers, start and goal drawn from the seed."""
    if world == "random":
        scenario = random_scenario(seed, n_moving=6, n_static=2, size_m=3.66, max_speed=s.obstacle_speed)
        walls = None
    else:
        scenario = make_map_scenario(world, MAP_MOVERS[world], seed, speed=(0.4 * s.obstacle_speed, s.obstacle_speed))
        walls = occupied_cells(scenario.grid)
    sim = DynamicScene(scenario, velocity_change_rate=MODES[mode], seed=seed)
    as_array = lambda p: np.array(p.position, dtype=np.float64)  # noqa: E731
    return World(sim, as_array(scenario.start), as_array(scenario.goal), walls)


def touches(driven: np.ndarray, before: Movers, after: Movers, radius: float, substeps: int, walls=None) -> bool:
    """Whether the disc driving the polyline ``driven`` ``(K, 2)`` touches a wall, or a mover going from before to after.

    Walls stand still: the polyline's exact distance to them decides.  The
    movers are checked at ``substeps`` instants, the robot placed by arc
    length along ``driven`` and each mover interpolated.
    """
    if walls is not None and LineString(driven).distance(walls) <= radius:
        return True
    length = float(np.linalg.norm(np.diff(driven, axis=0), axis=1).sum())
    for t in np.linspace(0.0, 1.0, substeps + 1)[1:]:
        centre = advance_along(driven, t * length)
        here = Point(*centre)
        if any(here.distance(Polygon(a + t * (b - a))) <= radius for a, b in zip(before.polygons, after.polygons)):
            return True
        discs = before.centres + t * (after.centres - before.centres)  # (K, 2)
        if np.any(np.linalg.norm(discs - centre, axis=1) <= before.radii + radius):
            return True
    return False


def run_episode(planner: Planner, world: World, seed: int, s: LoopSettings) -> Episode:
    """One seeded episode: plan, drive ``speed·dt`` along the plan, move the obstacles, check, repeat."""
    sim, robot, goal = world.sim, world.start.copy(), world.goal
    planner.reset(seed)  # each episode replays alone, whatever ran before it
    travelled, plan_ms, route, unplanned = 0.0, [], robot[None], 0
    for frame in range(s.max_frames):
        scene = sim.planning_scene(robot_radius=s.radius + s.margin)
        route, planned, ms = next_route(planner, scene, robot, goal, route, s, world.walls)
        plan_ms.append(ms)
        unplanned += not planned
        before = Movers.of(sim)  # the scene just planned in: the same instant
        driven = driven_along(route, s.speed * s.dt)
        route = remaining_after(route, s.speed * s.dt)
        sim.step(s.dt)
        collided = touches(driven, before, Movers.of(sim), s.radius, s.substeps, world.walls)
        travelled += float(np.linalg.norm(np.diff(driven, axis=0), axis=1).sum())
        robot = route[0]
        arrived = not collided and np.linalg.norm(robot - goal) <= s.goal_tolerance
        if collided or arrived:
            return Episode(arrived, collided, frame + 1, (frame + 1) * s.dt, travelled, plan_ms, unplanned)
    return Episode(False, False, s.max_frames, s.max_frames * s.dt, travelled, plan_ms, unplanned)


def next_route(planner: Planner, scene: Scene, robot, goal, route, s: LoopSettings, walls=None):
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
    return route, False, ms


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


def make_planner(device: str, compile_: bool, horizon: float = 0.0, s: LoopSettings = LoopSettings(),
                 world: str = "random") -> Planner:
    """The planner for ``world``, with prediction over ``horizon`` seconds (0: off) for the robot of ``s``.

    Off a map: the default engine.  On a map: the node's map engine (its
    defaults, 16 waypoints, the map's cell capacity), as ``map_rate`` runs it.
    """
    if world != "random":
        grid = scenario_io.load(world).grid  # the capacity depends on the map's size only
        return node_engine(grid, device, compile_, prediction_horizon_s=horizon, robot_speed=s.speed,
                           prediction_spread=s.spread)
    cfg = PlannerConfig(device=device, compile=compile_, edge_capacity=64, prediction_horizon_s=horizon,
                        robot_speed=s.speed, prediction_spread=s.spread)
    return Planner(cfg, hyperparams.load(hyperparams.shipped("paper_sepso_path")))


def warm_up(planner: Planner, world: str, s: LoopSettings) -> None:
    """Compile ``planner`` on a scene like the world's (the robot radius is compiled in)."""
    if world != "random":
        warmed(planner, scenario_io.load(world).grid, s.radius + s.margin)
        return
    warm = DynamicScene(random_scenario(0, n_moving=6, n_static=2, size_m=3.66))
    planner.warmup(warm.planning_scene(robot_radius=s.radius + s.margin))


def summarise(world: str, mode: str, prediction: bool, episodes: list[Episode], seeds: list[int]) -> dict:
    arrived = [e for e in episodes if e.arrived]
    return {
        "world": world,
        "mode": mode,
        "prediction": prediction,
        "seeds": len(episodes),
        "first_seed": seeds[0],
        "arrival_rate": len(arrived) / len(episodes),
        "collisions": sum(e.collided for e in episodes),
        "timeouts": sum(not e.arrived and not e.collided for e in episodes),
        "mean_time_to_goal_s": float(np.mean([e.time_s for e in arrived])) if arrived else float("nan"),
        "mean_travelled_m": float(np.mean([e.travelled_m for e in arrived])) if arrived else float("nan"),
        "mean_plan_ms": float(np.mean([m for e in episodes for m in e.plan_ms])),
        "p99_plan_ms": float(np.percentile([m for e in episodes for m in e.plan_ms], 99)),
        "frames_without_plan": sum(e.frames_without_plan for e in episodes),
        "collided_seeds": [seed for seed, e in zip(seeds, episodes) if e.collided],
        "timed_out_seeds": [seed for seed, e in zip(seeds, episodes) if not e.arrived and not e.collided],
    }


def format_table(rows: list[dict]) -> str:
    """The rows as a fixed-width table, then the seeds that collided or timed out."""
    head = (f"{'world':<10}{'mode':<8}{'prediction':>11}{'seeds':>11}{'arrived':>9}{'collisions':>11}{'timeouts':>9}"
            f"{'time s':>8}{'path m':>8}{'plan ms':>9}{'p99':>7}{'no plan':>9}")
    lines = [head, "-" * len(head)]
    for r in rows:
        seeds = f"{r['first_seed']}-{r['first_seed'] + r['seeds'] - 1}"
        lines.append(f"{r['world']:<10}{r['mode']:<8}{str(r['prediction']):>11}{seeds:>11}{r['arrival_rate']:>9.1%}"
                     f"{r['collisions']:>11}{r['timeouts']:>9}{r['mean_time_to_goal_s']:>8.1f}{r['mean_travelled_m']:>8.2f}"
                     f"{r['mean_plan_ms']:>9.2f}{r['p99_plan_ms']:>7.1f}{r['frames_without_plan']:>9}")
    for kind in ("collided", "timed_out"):
        lines += [f"{kind} seeds, {r['world']}, {r['mode']}, prediction {r['prediction']}: {r[kind + '_seeds']}"
                  for r in rows if r[kind + "_seeds"]]
    return "\n".join(lines)


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--worlds", default="random", help=f"comma-separated subset of {','.join(WORLDS)} (default random)")
    p.add_argument("--seeds", type=int, default=100, help="episodes per world, mode and setting (default 100)")
    p.add_argument("--first-seed", type=int, default=0,
                   help="seed of the first episode (default 0; the settings were chosen on 0-99, 1000 on is held out)")
    p.add_argument("--modes", default=",".join(MODES), help="comma-separated subset of bounce,random")
    p.add_argument("--prediction", choices=("off", "on", "both"), default="both",
                   help="run the planner without, with or both ways (default both)")
    p.add_argument("--horizon", type=float, default=LoopSettings.horizon,
                   help=f"prediction horizon in seconds (default {LoopSettings.horizon})")
    p.add_argument("--spread", type=float, default=LoopSettings.spread,
                   help=f"prediction clearance growth in m/s (default {LoopSettings.spread})")
    p.add_argument("--max-frames", type=int, default=0,
                   help=f"frames before an episode times out (default {LoopSettings.max_frames}, "
                        f"{MAP_LOOP.max_frames} on a map)")
    add_run_args(p)
    args = p.parse_args(argv)
    if args.seeds < 1 or args.first_seed < 0 or any(m not in MODES for m in args.modes.split(",")):
        p.error(f"--seeds must be >= 1, --first-seed >= 0 and --modes a subset of {list(MODES)}")
    if any(w not in WORLDS for w in args.worlds.split(",")):
        p.error(f"--worlds must be a subset of {list(WORLDS)}")
    if not 0.0 < args.horizon <= 600.0 or not 0.0 <= args.spread <= 100.0 or args.max_frames < 0:
        p.error("--horizon must be in (0, 600] seconds, --spread in [0, 100] m/s and --max-frames >= 1")
    return args


def world_settings(world: str, args) -> LoopSettings:
    """The robot and episode of ``world`` (``MAP_LOOP`` on a map), with the command line's changes."""
    base = LoopSettings() if world == "random" else MAP_LOOP
    return replace(base, horizon=args.horizon, spread=args.spread, max_frames=args.max_frames or base.max_frames)


def main(argv=None) -> int:
    args = parse_args(argv)
    apply_threads(args)
    seeds = list(range(args.first_seed, args.first_seed + args.seeds))
    rows = []
    for world in args.worlds.split(","):
        settings = world_settings(world, args)
        for prediction in {"off": (False,), "on": (True,), "both": (False, True)}[args.prediction]:
            planner = make_planner(args.device, not args.no_compile, settings.horizon if prediction else 0.0, settings,
                                   world)
            warm_up(planner, world, settings)
            for mode in args.modes.split(","):
                episodes = [run_episode(planner, make_world(world, seed, mode, settings), seed, settings)
                            for seed in seeds]
                rows.append(summarise(world, mode, prediction, episodes, seeds))
                print(f"  {world}, {mode}, prediction {'on' if prediction else 'off'}: done", file=sys.stderr, flush=True)
    print(format_table(rows))
    write_json(rows, args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
