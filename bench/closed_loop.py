#!/usr/bin/env python3
"""Closed loop: does a robot that follows the latest plan reach the goal without touching a moving obstacle?

Each episode is a seeded random scene (``random_scenario``: moving and static
obstacles, a free start and goal) run frame by frame: the planner plans from
the robot's position to the (fixed) goal on the current obstacles, then the
robot drives ``speed · dt`` along that plan while the obstacles move for
``dt``.  A collision is the robot disc (``radius``) touching a true obstacle
at any of ``substeps`` instants inside the frame, both sides interpolated,
checked with shapely (not the engine).  Two motion modes: constant velocity
with bouncing, and random velocity changes.  Each mode runs the planner with
and without the moving-obstacle prediction term (``prediction_horizon_s``),
on the same seeds.  The robot's recoveries for a frame without a
collision-free plan, in the spirit of Nav2's: an occupied goal sends it to
the free point nearest the goal (a staging point, planned to like the goal);
a start inside the inflated margin backs it straight away from the nearest
obstacle; otherwise it keeps what is left of its last plan.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass

import numpy as np
from shapely.geometry import Point, Polygon
from shapely.ops import nearest_points

from sepso_planner.engine import hyperparams
from sepso_planner.engine.config import PlannerConfig
from sepso_planner.engine.planner import Planner
from sepso_planner.engine.scene import Scene
from sepso_planner.engine.status import PlanStatus
from sepso_sim.dynamic_scene import DynamicScene
from sepso_sim.follow import remaining_after
from sepso_sim.random_scene import random_scenario

from benchlib.cli import add_run_args, apply_threads, write_json

MODES = {"bounce": 0.0, "random": 0.2}  # velocity changes per second and obstacle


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


@dataclass
class Episode:
    arrived: bool
    collided: bool
    frames: int
    time_s: float
    travelled_m: float
    plan_ms: list
    frames_without_plan: int = 0


def touches(robot: np.ndarray, polygons_before, polygons_after, radius: float, substeps: int, robot_after) -> bool:
    """Whether the disc moving from ``robot`` to ``robot_after`` touches an obstacle moving from before to after."""
    for t in np.linspace(0.0, 1.0, substeps + 1)[1:]:
        centre = Point(*(robot + t * (robot_after - robot)))
        for a, b in zip(polygons_before, polygons_after):
            if centre.distance(Polygon(a + t * (b - a))) <= radius:
                return True
    return False


def run_episode(planner: Planner, seed: int, mode: str, s: LoopSettings) -> Episode:
    """One seeded episode: plan, drive ``speed·dt`` along the plan, move the obstacles, check, repeat."""
    scenario = random_scenario(seed, n_moving=6, n_static=2, size_m=3.66, max_speed=s.obstacle_speed)
    sim = DynamicScene(scenario, velocity_change_rate=MODES[mode], seed=seed)
    robot = np.array(scenario.start.position, dtype=np.float64)
    goal = np.array(scenario.goal.position, dtype=np.float64)
    planner.reset(seed)  # each episode replays alone, whatever ran before it
    travelled, plan_ms, route, unplanned = 0.0, [], robot[None], 0
    for frame in range(s.max_frames):
        scene = sim.planning_scene(robot_radius=s.radius + s.margin)
        route, planned, ms = next_route(planner, scene, robot, goal, route, s)
        plan_ms.append(ms)
        unplanned += not planned
        before = [np.array(o.polygon) for o in scene.obstacles]  # the scene just planned in: the same instant
        route = remaining_after(route, s.speed * s.dt)
        sim.step(s.dt)
        after = [np.array(polygon) for _, polygon, _, _ in sim.obstacle_states()]  # translated, no re-check
        collided = touches(robot, before, after, s.radius, s.substeps, route[0])
        travelled += float(np.linalg.norm(route[0] - robot))
        robot = route[0]
        arrived = not collided and np.linalg.norm(robot - goal) <= s.goal_tolerance
        if collided or arrived:
            return Episode(arrived, collided, frame + 1, (frame + 1) * s.dt, travelled, plan_ms, unplanned)
    return Episode(False, False, s.max_frames, s.max_frames * s.dt, travelled, plan_ms, unplanned)


def next_route(planner: Planner, scene: Scene, robot, goal, route, s: LoopSettings):
    """The route ``(K, 2)`` to drive this frame, whether it is a new plan to the goal, and the plan ms spent."""
    result = planner.plan(scene, robot, goal)
    ms = result.elapsed_s * 1e3
    if result.collision_free:
        return result.waypoints, True, ms
    if result.status == PlanStatus.GOAL_IN_COLLISION:
        staging = staging_point(scene, goal, scene.robot_radius + s.radius)
        if staging is not None:
            detour = planner.plan(scene, robot, staging)
            ms += detour.elapsed_s * 1e3
            if detour.collision_free:
                return detour.waypoints, False, ms
    if result.status == PlanStatus.START_IN_COLLISION:
        return backing_off(scene, robot, s.speed * s.dt), False, ms
    return route, False, ms


def staging_point(scene: Scene, goal: np.ndarray, clearance: float) -> np.ndarray | None:
    """The free point nearest ``goal`` on rings 0.1 m apart (up to 1 m), ``clearance`` from every obstacle."""
    rings = np.arange(1, 11)[:, None] * 0.1  # (R, 1) metres
    angles = np.linspace(0.0, 2.0 * np.pi, 16, endpoint=False)[None, :]  # (1, A)
    points = goal + np.stack([rings * np.cos(angles), rings * np.sin(angles)], axis=-1).reshape(-1, 2)  # (R·A, 2)
    polygons = [Polygon(o.polygon) for o in scene.obstacles]
    for p in points:
        if scene.bounds.contains(*p) and all(Point(*p).distance(poly) > clearance for poly in polygons):
            return p
    return None


def backing_off(scene: Scene, robot: np.ndarray, step: float) -> np.ndarray:
    """A straight route ``(2, 2)`` of length ``step`` directly away from the nearest obstacle, kept in bounds."""
    here = Point(*robot)
    nearest = min((Polygon(o.polygon) for o in scene.obstacles), key=here.distance)
    away = robot - np.array(nearest_points(nearest, here)[0].coords[0])
    norm = np.linalg.norm(away)
    target = robot + step * away / norm if norm > 0 else robot
    b = scene.bounds
    return np.vstack([robot, np.clip(target, (b.xmin, b.ymin), (b.xmax, b.ymax))])


def make_planner(device: str, compile_: bool, horizon: float = 0.0, s: LoopSettings = LoopSettings()) -> Planner:
    """The default planner, with prediction over ``horizon`` seconds (0: off) for the robot of ``s``."""
    cfg = PlannerConfig(device=device, compile=compile_, edge_capacity=64, prediction_horizon_s=horizon,
                        robot_speed=s.speed, prediction_spread=s.spread)
    return Planner(cfg, hyperparams.load(hyperparams.shipped("paper_sepso_path")))


def summarise(mode: str, prediction: bool, episodes: list[Episode]) -> dict:
    arrived = [e for e in episodes if e.arrived]
    return {
        "mode": mode,
        "prediction": prediction,
        "seeds": len(episodes),
        "arrival_rate": len(arrived) / len(episodes),
        "collisions": sum(e.collided for e in episodes),
        "timeouts": sum(not e.arrived and not e.collided for e in episodes),
        "mean_time_to_goal_s": float(np.mean([e.time_s for e in arrived])) if arrived else float("nan"),
        "mean_travelled_m": float(np.mean([e.travelled_m for e in arrived])) if arrived else float("nan"),
        "mean_plan_ms": float(np.mean([m for e in episodes for m in e.plan_ms])),
        "frames_without_plan": sum(e.frames_without_plan for e in episodes),
        "collided_seeds": [i for i, e in enumerate(episodes) if e.collided],
        "timed_out_seeds": [i for i, e in enumerate(episodes) if not e.arrived and not e.collided],
    }


def format_table(rows: list[dict]) -> str:
    """The rows as a fixed-width table, then the seeds that collided."""
    head = (f"{'mode':<8}{'prediction':>11}{'seeds':>7}{'arrived':>9}{'collisions':>11}{'timeouts':>9}"
            f"{'time s':>8}{'path m':>8}{'plan ms':>9}{'no plan':>9}")
    lines = [head, "-" * len(head)]
    for r in rows:
        lines.append(f"{r['mode']:<8}{str(r['prediction']):>11}{r['seeds']:>7}{r['arrival_rate']:>9.1%}{r['collisions']:>11}"
                     f"{r['timeouts']:>9}{r['mean_time_to_goal_s']:>8.1f}{r['mean_travelled_m']:>8.2f}{r['mean_plan_ms']:>9.2f}"
                     f"{r['frames_without_plan']:>9}")
    for kind in ("collided", "timed_out"):
        lines += [f"{kind} seeds, {r['mode']}, prediction {r['prediction']}: {r[kind + '_seeds']}"
                  for r in rows if r[kind + "_seeds"]]
    return "\n".join(lines)


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--seeds", type=int, default=100, help="episodes per mode and setting (default 100)")
    p.add_argument("--modes", default=",".join(MODES), help="comma-separated subset of bounce,random")
    p.add_argument("--prediction", choices=("off", "on", "both"), default="both",
                   help="run the planner without, with or both ways (default both)")
    p.add_argument("--horizon", type=float, default=LoopSettings.horizon,
                   help=f"prediction horizon in seconds (default {LoopSettings.horizon})")
    p.add_argument("--spread", type=float, default=LoopSettings.spread,
                   help=f"prediction clearance growth in m/s (default {LoopSettings.spread})")
    p.add_argument("--max-frames", type=int, default=LoopSettings.max_frames,
                   help=f"frames before an episode times out (default {LoopSettings.max_frames})")
    add_run_args(p)
    args = p.parse_args(argv)
    if args.seeds < 1 or any(m not in MODES for m in args.modes.split(",")):
        p.error(f"--seeds must be >= 1 and --modes a subset of {list(MODES)}")
    if not 0.0 < args.horizon <= 600.0 or not 0.0 <= args.spread <= 100.0 or args.max_frames < 1:
        p.error("--horizon must be in (0, 600] seconds, --spread in [0, 100] m/s and --max-frames >= 1")
    return args


def main(argv=None) -> int:
    args = parse_args(argv)
    apply_threads(args)
    settings = LoopSettings(horizon=args.horizon, spread=args.spread, max_frames=args.max_frames)
    warm = DynamicScene(random_scenario(0, n_moving=6, n_static=2, size_m=3.66))
    warm_scene = warm.planning_scene(robot_radius=settings.radius + settings.margin)  # the radius is compiled in
    rows = []
    for prediction in {"off": (False,), "on": (True,), "both": (False, True)}[args.prediction]:
        planner = make_planner(args.device, not args.no_compile, settings.horizon if prediction else 0.0, settings)
        planner.warmup(warm_scene)
        for mode in args.modes.split(","):
            episodes = [run_episode(planner, seed, mode, settings) for seed in range(args.seeds)]
            rows.append(summarise(mode, prediction, episodes))
            print(f"  {mode}, prediction {'on' if prediction else 'off'}: done", file=sys.stderr, flush=True)
    print(format_table(rows))
    write_json(rows, args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
