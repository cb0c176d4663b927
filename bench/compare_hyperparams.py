#!/usr/bin/env python3
"""Hyper-parameter sets compared on held-out seeds of a dynamic scenario.

Plans the first N frames of a scenario (the paper's by default) with the
default planner (PI, AT and shortcut on) once per seed and per set, planned
as the evolver plans it (a map scenario with 16 waypoints and the node's
robot radius unless ``--scenario`` says ``NAME:waypoints=W:radius=R``), and
prints per set the mean length of the collision-free paths, its spread over the seeds, the
iterations and milliseconds per frame and the frames without a
collision-free path.  The planner's seeds are its own random streams, which
the evolver never draws from, so every seed here is held out from evolution.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from sepso_planner.engine import hyperparams
from sepso_planner.engine.config import PlannerConfig
from sepso_planner.engine.planner import Planner
from sepso_planner.evolver.scenarios import parse_spec
from sepso_sim import scenario as scenario_io

from benchlib.cli import add_run_args, apply_threads, write_json
from sepso_sim.frames import stepped_frames

DEFAULT_SETS = ("evolved_path", "paper_sepso_path", "paper_dtpso")


def resolve(name: str) -> Path:
    """A shipped set by name, or a YAML path."""
    return Path(name) if Path(name).suffix else hyperparams.shipped(name)


def run_seed(hyper, config: PlannerConfig, frames) -> dict:
    """One planner over every frame: means of length, iterations and time, and frames without a free path."""
    planner = Planner(config, hyper)
    planner.warmup(frames[0][0])
    results = [planner.plan(scene, start, goal) for scene, start, goal in frames]
    free = [r.length for r in results if r.collision_free]
    return {
        "length": float(np.mean(free)) if free else float("nan"),  # collision-free paths only
        "iterations": float(np.mean([r.iterations for r in results])),
        "ms": 1e3 * float(np.mean([r.elapsed_s for r in results])),
        "not_free": int(sum(not r.collision_free for r in results)),
    }


def compare(names, seeds, frames, base: PlannerConfig) -> list[dict]:
    """One row per set, averaged over ``seeds``."""
    rows = []
    for name in names:
        hyper = hyperparams.load(resolve(name), expect_groups=base.groups)
        runs = [run_seed(hyper, base.with_changes(seed=s), frames) for s in seeds]
        lengths = np.array([r["length"] for r in runs])
        rows.append({
            "set": name,
            "seeds": list(seeds),
            "frames": len(frames),
            "mean_length_m": float(lengths.mean()),
            "length_spread_m": float(lengths.std()),
            "iterations_per_frame": float(np.mean([r["iterations"] for r in runs])),
            "ms_per_frame": float(np.mean([r["ms"] for r in runs])),
            "frames_without_free_path": int(sum(r["not_free"] for r in runs)),
        })
    return rows


def format_table(rows: list[dict]) -> str:
    head = (f"{'set':<20}{'frames':>7}{'seeds':>6}{'length m':>10}{'± seeds':>9}{'iter/frame':>11}"
            f"{'ms/frame':>10}{'not free':>9}")
    lines = [head, "-" * len(head)]
    for r in rows:
        lines.append(
            f"{r['set']:<20}{r['frames']:>7}{len(r['seeds']):>6}{r['mean_length_m']:>10.4f}{r['length_spread_m']:>9.4f}"
            f"{r['iterations_per_frame']:>11.2f}{r['ms_per_frame']:>10.2f}{r['frames_without_free_path']:>9}"
        )
    return "\n".join(lines)


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--sets", default=",".join(DEFAULT_SETS), help="comma-separated shipped names or YAML paths")
    p.add_argument("--seeds", default="1000,1001,1002", help="planner seeds (default 1000,1001,1002)")
    p.add_argument("--frames", type=int, default=100, help="frames per seed (default 100)")
    p.add_argument("--scenario", default="paper", help="scenario name or YAML path, [:frames=F][:step=S]"
                   "[:waypoints=W][:radius=R] (default paper; frames from --frames, step 1; a map: 16 waypoints "
                   "and 0.08 m unless named)")
    add_run_args(p)
    args = p.parse_args(argv)
    try:
        args.seed_list = [int(s) for s in args.seeds.split(",")]
    except ValueError:
        p.error(f"--seeds: expected comma-separated integers, got {args.seeds!r}")
    if args.frames < 1 or args.threads < 0:
        p.error("--frames must be >= 1 and --threads >= 0")
    return args


def main(argv=None) -> int:
    args = parse_args(argv)
    apply_threads(args)
    try:
        spec = parse_spec(args.scenario, {"frames": args.frames, "frame_step": 1, "repeats": 1, "frame": 0})
        scenario = scenario_io.load(spec.name)
        base, radius = spec.planned_as(PlannerConfig(device=args.device, compile=not args.no_compile),
                                       scenario.grid is not None)
        frames = stepped_frames(scenario, spec.frames, radius, step=spec.frame_step)
        rows = compare(args.sets.split(","), args.seed_list, frames, base)
    except (ValueError, FileNotFoundError) as exc:
        print(f"compare_hyperparams: {exc}", file=sys.stderr)
        return 2
    print(f"scenario {args.scenario} ({base.waypoints} waypoints, robot radius {radius} m), {spec.frames} frames, "
          f"seeds {args.seeds}, device {base.torch_device()}")
    print(format_table(rows))
    write_json(rows, args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
