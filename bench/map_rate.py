#!/usr/bin/env python3
"""Plan rate on real maps: map intake, first plans and replans between seeded start/goal pairs, node defaults.

For each map scenario (``depot``, ``warehouse``): the time the node's map
intake takes (OccupancyGrid values -> checked grid -> distance transform ->
device), then ``--pairs`` seeded start/goal pairs at least ``--min-distance``
apart on free cells, each planned once from scratch (a first plan: grid
route prior) and ``--replans`` times more while the scenario's boxes and
walkers move on (PI from the last path).  The planner is the node's: its
default parameters with ``use_map``, 16 waypoints and the map's cell
capacity.  Every returned path is checked independently with shapely
against the occupied cells (exact squares) and the moving things of its
frame at the robot radius.  The length is reported against the straight
line and, on each pair's first and last frame, against the optimum's
lower bound on that snapshot (:mod:`benchlib.map_reference`: a visibility
graph around the walls and the frame's movers, all grown by at most the
robot radius), so ``len/opt`` can only overstate SEPSO's excess.

Settings (16 waypoints, 16 samples a segment) were chosen on the shipped
scenarios' own start and goal; the pairs here come from ``--seed`` (1000 by
default), so the figures are on held-out work.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np
import torch

from sepso_planner.demo.shapely_check import occupied_cells, path_collides
from sepso_planner.engine.grid_map import GridMap
from sepso_planner.engine.planner import Planner
from sepso_sim import scenario as scenario_io
from sepso_sim.dynamic_scene import DynamicScene

from benchlib.cli import add_run_args, apply_threads, write_json
from benchlib.map_engine import NODE_RADIUS, node_engine, warmed
from benchlib.map_reference import MapReference

def intake_ms(grid: GridMap, engine: Planner) -> float:
    """What the node's intake does with a map message, timed: check, threshold, distance transform, upload."""
    h, w = grid.shape
    values = np.where(grid.occupied, 100, 0).astype(np.int8).reshape(-1)
    t0 = time.perf_counter()
    fresh = GridMap.from_values(values, w, h, grid.resolution, (*grid.origin, 0.0))
    fresh.field(engine.device, samples=engine.config.grid_samples, capacity=engine.config.grid_capacity)
    return 1e3 * (time.perf_counter() - t0)


def free_pairs(grid: GridMap, rng, count: int, min_distance: float, clearance: float) -> list:
    """``count`` start/goal pairs on cells with ``clearance``, at least ``min_distance`` apart."""
    rows, cols = np.nonzero(grid.clearance > clearance)
    pairs = []
    while len(pairs) < count:
        a, b = (grid.centre_of(rows[i], cols[i]) for i in rng.integers(len(rows), size=2))
        if np.linalg.norm(b - a) >= min_distance:
            pairs.append((a, b))
    return pairs


def optimum_ratio(reference: MapReference, result, sim: DynamicScene, start, goal) -> float | None:
    """SEPSO's length over the lower bound of this snapshot's optimum; None without a path or a reference."""
    best = reference.shortest(start, goal, [o.polygon for o in sim.obstacles()],
                              [(d.center, d.radius) for d in sim.discs()])
    return result.length / best.length if best is not None and best.length > 0 else None


def run_map(name: str, args) -> dict:
    scenario = scenario_io.load(name)
    grid = scenario.grid
    engine = node_engine(grid, args.device, not args.no_compile, **({"particles": args.particles} if args.particles else {}))
    radius = NODE_RADIUS
    warm = warmed(engine, grid, radius)
    intake = intake_ms(grid, engine)
    walls = occupied_cells(grid)
    reference = MapReference(grid, radius)
    rng = np.random.default_rng(args.seed)
    first, replans, free, touching, ratio, to_optimum = [], [], 0, 0, [], []
    for start, goal in free_pairs(grid, rng, args.pairs, args.min_distance, radius + 0.3):
        sim = DynamicScene(scenario, velocity_change_rate=0.1, seed=int(rng.integers(1 << 31)))
        engine.reset()
        for k in range(args.replans + 1):
            result = engine.plan(sim.planning_scene(radius), start, goal)
            (first if k == 0 else replans).append(1e3 * result.elapsed_s)
            if result.collision_free:
                free += 1
                touching += path_collides(result.waypoints, [o.polygon for o in sim.obstacles()], radius, sim.discs(), walls)
                ratio.append(result.length / float(np.linalg.norm(goal - start)))
                if k in (0, args.replans):
                    to_optimum.append(optimum_ratio(reference, result, sim, start, goal))
            sim.step()
    f, r = np.array(first), np.array(replans)
    plans = len(first) + len(replans)
    return {"map": name, "cells": int(grid.occupied.size), "intake_ms": intake, "warmup_s": warm,
            "pairs": args.pairs, "plans": plans, "first_ms_mean": float(f.mean()), "first_ms_p95": float(np.percentile(f, 95)),
            "replan_ms_mean": float(r.mean()) if r.size else float("nan"),
            "replan_ms_p99": float(np.percentile(r, 99)) if r.size else float("nan"),
            "replans_per_s": float(1e3 / r.mean()) if r.size else float("nan"),
            "all_ms_p99": float(np.percentile(np.concatenate([f, r]), 99)),  # first plans and replans together
            "free": free, "touching_shapely": touching,
            "length_over_straight_mean": float(np.mean(ratio)) if ratio else float("nan"),
            "length_over_straight_max": float(np.max(ratio)) if ratio else float("nan"),
            **optimum_columns([r for r in to_optimum if r is not None]),
            "robot_radius": radius, "torch_threads": torch.get_num_threads()}


def optimum_columns(ratios: list[float]) -> dict:
    """Mean and largest length over the optimum's lower bound, and how many snapshots had one."""
    return {"optimum_frames": len(ratios),
            "length_over_optimum_mean": float(np.mean(ratios)) if ratios else float("nan"),
            "length_over_optimum_max": float(np.max(ratios)) if ratios else float("nan")}


def format_table(rows: list[dict]) -> str:
    head = (f"{'map':<10}{'cells':>9}{'intake ms':>10}{'first ms':>9}{'p95':>7}{'replan ms':>10}{'p99':>7}"
            f"{'all p99':>8}{'plans/s':>8}{'free':>9}{'touching':>9}{'len/line':>9}{'len/opt':>8}{'max':>6}")
    lines = [head, "-" * len(head)]
    for r in rows:
        lines.append(f"{r['map']:<10}{r['cells']:>9}{r['intake_ms']:>10.0f}{r['first_ms_mean']:>9.1f}{r['first_ms_p95']:>7.1f}"
                     f"{r['replan_ms_mean']:>10.1f}{r['replan_ms_p99']:>7.1f}{r['all_ms_p99']:>8.1f}{r['replans_per_s']:>8.1f}"
                     f"{r['free']:>5}/{r['plans']:<3}{r['touching_shapely']:>9}{r['length_over_straight_mean']:>9.3f}"
                     f"{r['length_over_optimum_mean']:>8.3f}{r['length_over_optimum_max']:>6.2f}")
    return "\n".join(lines)


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--maps", default="depot,warehouse", help="map scenarios, comma-separated (default depot,warehouse)")
    p.add_argument("--pairs", type=int, default=30, help="start/goal pairs per map (default 30)")
    p.add_argument("--replans", type=int, default=10, help="replans per pair while things move (default 10)")
    p.add_argument("--min-distance", type=float, default=10.0, help="least start-goal distance, metres (default 10)")
    p.add_argument("--seed", type=int, default=1000, help="seed of the pairs and motion (default 1000: held out)")
    p.add_argument("--particles", type=int, default=0, help="particles per group (default: the node's)")
    add_run_args(p)
    args = p.parse_args(argv)
    if args.pairs < 1 or args.replans < 0:
        p.error("--pairs must be >= 1 and --replans >= 0")
    return args


def main(argv=None) -> int:
    args = parse_args(argv)
    apply_threads(args)
    rows = []
    for name in args.maps.split(","):
        try:
            rows.append(run_map(name, args))
        except ValueError as exc:
            print(f"map_rate: {exc}", file=sys.stderr)
            return 2
        print(f"  {name}: done", flush=True)
    print(format_table(rows))
    write_json(rows, args.json)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
