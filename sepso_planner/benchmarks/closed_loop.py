"""Closed loop: does a robot that follows the latest plan reach the goal without touching a moving obstacle?

Each episode is a seeded random scene (``random_scenario``: moving and static
obstacles, a free start and goal) run frame by frame: the planner plans from
the robot's position to the (fixed) goal on the current obstacles, then the
robot drives ``speed · dt`` along that plan while the obstacles move for
``dt``.  A collision is the robot disc (``radius``) touching a true obstacle
at any of ``substeps`` instants inside the frame, both sides interpolated,
checked with shapely (not the engine).  Two motion modes: constant velocity
with bouncing, and random velocity changes.  The engine has no
moving-obstacle prediction term yet (issue 6); until it does, only the
planner without prediction runs here.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass

import numpy as np
from shapely.geometry import Point, Polygon

from sepso_planner import hyperparams
from sepso_planner.config import PlannerConfig
from sepso_planner.planner import Planner
from sepso_sim.dynamic_scene import DynamicScene
from sepso_sim.follow import advance_along
from sepso_sim.random_scene import random_scenario

from .cli import add_run_args, apply_threads, write_json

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


@dataclass
class Episode:
    arrived: bool
    collided: bool
    frames: int
    time_s: float
    travelled_m: float
    plan_ms: list


def touches(robot: np.ndarray, polygons_before, polygons_after, radius: float, substeps: int, robot_after) -> bool:
    """Whether the disc moving from ``robot`` to ``robot_after`` touches an obstacle moving from before to after."""
    for t in np.linspace(0.0, 1.0, substeps + 1)[1:]:
        centre = Point(*(robot + t * (robot_after - robot)))
        for a, b in zip(polygons_before, polygons_after):
            if centre.distance(Polygon(a + t * (b - a))) <= radius:
                return True
    return False


def run_episode(planner: Planner, seed: int, mode: str, s: LoopSettings) -> Episode:
    scenario = random_scenario(seed, n_moving=6, n_static=2, size_m=3.66, max_speed=s.obstacle_speed)
    sim = DynamicScene(scenario, velocity_change_rate=MODES[mode], seed=seed)
    robot = np.array(scenario.start.position, dtype=np.float64)
    goal = np.array(scenario.goal.position, dtype=np.float64)
    planner.reset()
    travelled, plan_ms, path = 0.0, [], None
    for frame in range(s.max_frames):
        scene = sim.planning_scene(robot_radius=s.radius + s.margin)
        result = planner.plan(scene, robot, goal)
        plan_ms.append(result.elapsed_s * 1e3)
        if result.collision_free:
            path = result.waypoints
        before = [np.array(o.polygon) for o in sim.obstacles()]
        target = advance_along(np.vstack([robot, path[1:]]), s.speed * s.dt) if path is not None else robot
        sim.step(s.dt)
        after = [np.array(o.polygon) for o in sim.obstacles()]
        if touches(robot, before, after, s.radius, s.substeps, target):
            return Episode(False, True, frame + 1, (frame + 1) * s.dt, travelled, plan_ms)
        travelled += float(np.linalg.norm(target - robot))
        robot = target
        if np.linalg.norm(robot - goal) <= s.goal_tolerance:
            return Episode(True, False, frame + 1, (frame + 1) * s.dt, travelled, plan_ms)
    return Episode(False, False, s.max_frames, s.max_frames * s.dt, travelled, plan_ms)


def make_planner(device: str, compile_: bool) -> Planner:
    cfg = PlannerConfig(device=device, compile=compile_, edge_capacity=64)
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
    }


def format_table(rows: list[dict]) -> str:
    head = f"{'mode':<8}{'prediction':>11}{'seeds':>7}{'arrived':>9}{'collisions':>11}{'timeouts':>9}{'time s':>8}{'path m':>8}{'plan ms':>9}"
    lines = [head, "-" * len(head)]
    for r in rows:
        lines.append(f"{r['mode']:<8}{str(r['prediction']):>11}{r['seeds']:>7}{r['arrival_rate']:>9.1%}{r['collisions']:>11}"
                     f"{r['timeouts']:>9}{r['mean_time_to_goal_s']:>8.1f}{r['mean_travelled_m']:>8.2f}{r['mean_plan_ms']:>9.2f}")
    return "\n".join(lines)


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--seeds", type=int, default=100, help="episodes per mode and setting (default 100)")
    p.add_argument("--modes", default=",".join(MODES), help="comma-separated subset of bounce,random")
    add_run_args(p)
    args = p.parse_args(argv)
    if args.seeds < 1 or any(m not in MODES for m in args.modes.split(",")):
        p.error(f"--seeds must be >= 1 and --modes a subset of {list(MODES)}")
    return args


def main(argv=None) -> int:
    args = parse_args(argv)
    apply_threads(args)
    settings = LoopSettings()
    rows = []
    planner = make_planner(args.device, not args.no_compile)
    planner.warmup(DynamicScene(random_scenario(0, n_moving=6, n_static=2, size_m=3.66)).planning_scene())
    for mode in args.modes.split(","):
        episodes = [run_episode(planner, seed, mode, settings) for seed in range(args.seeds)]
        rows.append(summarise(mode, False, episodes))
        print(f"  {mode}: done", file=sys.stderr, flush=True)
    print(format_table(rows))
    write_json(rows, args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
