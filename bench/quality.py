#!/usr/bin/env python3
"""Quality benchmark: the same frames through SEPSO, the exact optimum and RRT*, per scenario.

For each scenario, N frames are stepped once and given to every planner:
SEPSO with the default configuration and with the paper's (no shortcut),
each one persistent planner across the frames (PI uses the previous frame:
warm, compiled); the exact shortest path by a visibility graph rebuilt
every frame (cold); and OMPL's RRT* (a fresh tree every frame, cold) with
time budgets of 1, 3 and 10 times default SEPSO's mean plan time on that
scenario, its set-up untimed.  Each plan is timed as one call (warm-up
excluded).  Every
returned path is checked outside the planners with shapely against the
frame's obstacles; length ratios are per frame against the optimum.

On the map scenarios (``depot``, ``warehouse``) SEPSO is the node's map
engine (its defaults, 16 waypoints; ``benchlib.map_engine``), the
optimum is the lower bound of ``benchlib.map_reference`` (a visibility
graph around the walls and the frame's movers, walls built once and not
timed, the movers' union timed per frame), RRT* sees the walls as one more
prepared geometry, and the check includes the occupied cells.  With
``--radius 0`` a map scenario plans for the node's robot radius (0.08 m).
"""

from __future__ import annotations

import argparse
import csv
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np
import torch

from sepso_planner.engine import hyperparams
from sepso_planner.engine.config import MAP_WAYPOINTS, PlannerConfig
from sepso_planner.engine.planner import Planner
from sepso_sim import scenario as scenario_io

from benchlib.cli import add_run_args, apply_threads, write_json
from benchlib.map_engine import NODE_RADIUS, node_engine, warmed
from benchlib.map_reference import MapReference
from sepso_sim.frames import stepped_frames
from benchlib.sampling_peer import SamplingPeer
from sepso_planner.demo.shapely_check import occupied_cells, path_collides
from benchlib.visibility_graph import CIRCUMSCRIBED, shortest_path

SCENARIOS = ("paper", "crowded", "nonconvex", "large")
MAP_SCENARIOS = ("depot", "warehouse")
RRT_BUDGETS = (1, 3, 10)  # RRT*'s time budget, in multiples of default SEPSO's mean plan time on the scenario
PLANNERS = ("sepso_default", "sepso_paper", "visibility_graph", *(f"rrt_star_{k}x" for k in RRT_BUDGETS))
OPTIMUM = "visibility_graph"
COLUMNS = (
    "scenario", "planner", "frames", "ms_mean", "ms_p95", "ms_p95_solvable", "plans_per_s", "mean_length_m",
    "length_ratio_to_optimum", "frames_colliding", "frames_no_path",
)


@dataclass(frozen=True)
class Outcome:
    """One planner on one frame: wall time and the path, None when it returned no valid path."""

    seconds: float
    waypoints: np.ndarray | None  # (P, 2)

    @property
    def length(self) -> float:
        if self.waypoints is None:
            return float("nan")
        return float(np.linalg.norm(np.diff(self.waypoints, axis=0), axis=1).sum())


def timed(plan: Callable, frames) -> list[Outcome]:
    """Run ``plan(scene, start, goal) -> waypoints | None`` on each frame, timing each call."""
    outcomes = []
    for scene, start, goal in frames:
        t0 = time.perf_counter()
        waypoints = plan(scene, start, goal)
        outcomes.append(Outcome(time.perf_counter() - t0, waypoints))
    return outcomes


def sepso_plan(config: PlannerConfig, first_scene, shortcut: bool = True) -> Callable:
    """A warmed-up persistent SEPSO planner as a plan function (no path unless status OK).

    Off a map, the engine of ``config``; on one, the node's map engine.
    """
    grid = first_scene.grid
    if grid is None:
        planner = Planner(config.with_changes(shortcut=shortcut), hyperparams.load(hyperparams.shipped("paper_sepso_path")))
        planner.warmup(first_scene)
    else:
        planner = node_engine(grid, config.device, config.compile, seed=config.seed, shortcut=shortcut)
        warmed(planner, grid, first_scene.robot_radius)

    def plan(scene, start, goal):
        result = planner.plan(scene, start, goal)
        return result.waypoints if result.ok else None

    return plan


def optimum_plan(scene, start, goal):
    """The visibility graph's exact shortest path inside the planning bounds, rebuilt from scratch for this frame."""
    best = shortest_path([o.polygon for o in scene.obstacles], start, goal, scene.robot_radius, scene.bounds)
    return None if best is None else best.waypoints


def map_optimum_plan(grid, radius: float) -> Callable:
    """The map reference's lower-bound path per frame (its walls built here, once)."""
    reference = MapReference(grid, radius)

    def plan(scene, start, goal):
        best = reference.shortest(start, goal, [o.polygon for o in scene.obstacles],
                                  [(d.center, d.radius) for d in scene.discs])
        return None if best is None else best.waypoints

    return plan


def run_scenario(frames, base: PlannerConfig, seed: int) -> dict[str, list[Outcome]]:
    """Every planner of ``PLANNERS`` on ``frames``; RRT*'s budget is default SEPSO's mean time."""
    torch._dynamo.reset()  # a fresh compile cache per scenario: no recompile limit, no stale guards
    first = frames[0][0]
    grid = first.grid
    runs = {
        "sepso_default": timed(sepso_plan(base, first), frames),
        "sepso_paper": timed(sepso_plan(base, first, shortcut=False), frames),
        "visibility_graph": timed(optimum_plan if grid is None else map_optimum_plan(grid, first.robot_radius), frames),
    }
    walls = None if grid is None else occupied_cells(grid).buffer(first.robot_radius * CIRCUMSCRIBED)
    sepso_s = float(np.mean([o.seconds for o in runs["sepso_default"]]))
    for k in RRT_BUDGETS:
        peer = SamplingPeer(k * sepso_s, seed, walls=walls)
        runs[f"rrt_star_{k}x"] = [Outcome(plan.solve_s, plan.waypoints) for plan in (peer.plan(*f) for f in frames)]
    return runs


def summarise(scenario: str, planner: str, outcomes: list[Outcome], optimum: list[Outcome], frames) -> dict:
    """One table row: timing, lengths against the optimum, shapely-checked collisions, misses."""
    ms = 1e3 * np.array([o.seconds for o in outcomes])  # (F,)
    # Frames the optimum solved: where no path exists a planner may refuse at once (a start inside an
    # obstacle) or search until its limit, so a p95 over every frame mixes those in with the plans.
    solvable = ms[[best.waypoints is not None for best in optimum]]
    ratios = [o.length / best.length for o, best in zip(outcomes, optimum)
              if o.waypoints is not None and best.waypoints is not None and best.length > 0]
    walls = None if frames[0][0].grid is None else occupied_cells(frames[0][0].grid)
    colliding = sum(
        o.waypoints is not None and path_collides(o.waypoints, [ob.polygon for ob in scene.obstacles], scene.robot_radius,
                                                  scene.discs, walls)
        for o, (scene, _, _) in zip(outcomes, frames)
    )
    lengths = [o.length for o in outcomes if o.waypoints is not None]
    return {
        "scenario": scenario,
        "planner": planner,
        "frames": len(outcomes),
        "ms_mean": float(ms.mean()),
        "ms_p95": float(np.percentile(ms, 95)),
        "ms_p95_solvable": float(np.percentile(solvable, 95)) if solvable.size else float("nan"),
        "plans_per_s": float(1e3 / ms.mean()),
        "mean_length_m": float(np.mean(lengths)) if lengths else float("nan"),
        "length_ratio_to_optimum": float(np.mean(ratios)) if ratios else float("nan"),
        "frames_colliding": int(colliding),
        "frames_no_path": int(sum(o.waypoints is None for o in outcomes)),
    }


def format_table(rows: list[dict]) -> str:
    """The rows as a fixed-width text table."""
    head = (f"{'scenario':<10}{'planner':<18}{'frames':>7}{'ms mean':>9}{'ms p95':>9}{'p95 solvable':>13}"
            f"{'plans/s':>9}{'length m':>10}{'/optimum':>10}{'colliding':>10}{'no path':>8}")
    lines = [head, "-" * len(head)]
    for r in rows:
        lines.append(
            f"{r['scenario']:<10}{r['planner']:<18}{r['frames']:>7}{r['ms_mean']:>9.2f}{r['ms_p95']:>9.2f}"
            f"{r['ms_p95_solvable']:>13.2f}{r['plans_per_s']:>9.1f}{r['mean_length_m']:>10.3f}"
            f"{r['length_ratio_to_optimum']:>10.4f}"
            f"{r['frames_colliding']:>10}{r['frames_no_path']:>8}"
        )
    lines.append("(the optimum touches obstacles at its bends by construction, so the touching check counts it)")
    return "\n".join(lines)


def json_value(value):
    """``value``, with NaN (no frame to average) as null so the file stays strict JSON."""
    return None if isinstance(value, float) and not np.isfinite(value) else value


def write_csv(rows: list[dict], path: Path) -> None:
    with open(path, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=COLUMNS)
        writer.writeheader()
        writer.writerows(rows)


def plot(runs: dict[str, dict[str, list[Outcome]]], rows: list[dict], path: Path) -> None:
    """Per scenario: a box plot of plan times (log scale) over a bar plot of length / optimum."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, len(runs), figsize=(4.5 * len(runs), 7), squeeze=False)
    for col, (scenario, by_planner) in enumerate(runs.items()):
        names = list(by_planner)
        times = [[1e3 * o.seconds for o in by_planner[n]] for n in names]
        top, bottom = axes[0, col], axes[1, col]
        top.boxplot(times, tick_labels=names)
        top.set_yscale("log")
        top.set_title(scenario)
        top.set_ylabel("plan time, ms")
        ratio = {r["planner"]: r["length_ratio_to_optimum"] for r in rows if r["scenario"] == scenario}
        bottom.bar(names, [ratio[n] for n in names], color="tab:blue")
        bottom.axhline(1.03, color="tab:red", lw=1, ls="--", label="1.03 × optimum")
        bottom.set_ylim(0.95, max([1.1] + [v for v in ratio.values() if np.isfinite(v)]) + 0.02)
        bottom.set_ylabel("mean length / optimum")
        bottom.legend(loc="upper left")
        for ax in (top, bottom):
            ax.tick_params(axis="x", labelrotation=30)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--frames", type=int, default=200, help="frames per scenario (default 200)")
    p.add_argument("--scenarios", default=",".join(SCENARIOS),
                   help=f"comma-separated subset of {','.join(SCENARIOS + MAP_SCENARIOS)} (default {','.join(SCENARIOS)})")
    p.add_argument("--radius", type=float, default=0.0,
                   help=f"robot radius in metres (default 0; on a map 0 means the node's {NODE_RADIUS})")
    p.add_argument("--seed", type=int, default=0)
    add_run_args(p)
    p.add_argument("--out", default="bench/out/quality", help="folder for quality.csv and quality.png")
    args = p.parse_args(argv)
    if args.frames < 1:
        p.error("--frames must be >= 1")
    if args.radius < 0:
        p.error("--radius must be >= 0")
    return args


def main(argv=None) -> int:
    args = parse_args(argv)
    apply_threads(args)
    try:
        base = PlannerConfig(device=args.device, seed=args.seed, compile=not args.no_compile)
        scenarios = {name: scenario_io.load(name) for name in args.scenarios.split(",")}
    except ValueError as exc:
        print(f"quality: {exc}", file=sys.stderr)
        return 2
    print(f"{args.frames} frames per scenario, G={base.groups} N={base.particles} W={base.waypoints}, "
          f"device {base.torch_device()}, compile {base.compile}, {torch.get_num_threads()} torch threads "
          f"(on a map: the node's map engine, W={MAP_WAYPOINTS})", flush=True)
    runs, rows = {}, []
    for name, scenario in scenarios.items():
        t0 = time.perf_counter()
        radius = args.radius or (NODE_RADIUS if scenario.grid is not None else 0.0)
        frames = stepped_frames(scenario, args.frames, radius)
        runs[name] = run_scenario(frames, base, args.seed)
        rows += [summarise(name, p, runs[name][p], runs[name][OPTIMUM], frames) for p in PLANNERS]
        print(f"  {name}: done in {time.perf_counter() - t0:.1f} s", file=sys.stderr, flush=True)
    print(format_table(rows))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    write_csv(rows, out / "quality.csv")
    plot(runs, rows, out / "quality.png")
    write_json([{k: json_value(v) for k, v in r.items()} for r in rows], args.json)
    print(f"wrote {out / 'quality.csv'} and {out / 'quality.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
