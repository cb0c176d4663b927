#!/usr/bin/env python3
"""Scaling benchmark: SEPSO plan time against obstacle count, waypoints and particles.

Each point changes one dimension of the default configuration: obstacle
count on seeded random 4 m scenes (half moving), waypoints W and particles
G × N (G = 8, the hyper-parameter table's) on the paper scene.  Every point
gets a fresh compile cache and planner, a warm-up (excluded), then a few
timed frames.  Time per plan mixes cost per iteration with how soon AT
stops, so both are printed; the log-log slope of each says what grows
faster than linearly.  One configuration is then profiled with cProfile
and its time split into the planner's phases.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from sepso_planner.engine import hyperparams
from sepso_planner.engine.config import PlannerConfig
from sepso_planner.engine.planner import Planner
from sepso_sim import scenario as scenario_io
from sepso_sim.random_scene import random_scenario

from sepso_sim.frames import stepped_frames

OBSTACLES = (8, 32, 128, 512)
WAYPOINTS = (4, 8, 16, 32)
PARTICLES = (10, 40, 160, 640, 2500)  # N per group; with G = 8: 80 to 20 000 particles
MAP_SIZE_M = 4.0
# (label, function name, file suffix) of the planner phases, in call order
PHASES = (
    ("scene to tensors", "_problem_tensors", "planner.py"),
    ("start/goal check", "_check_request", "planner.py"),
    ("swarm init (PI)", "_initial_swarm", "planner.py"),
    ("iterations", "_run", "planner.py"),
    ("result + shortcut", "_result", "planner.py"),
)
# inside the iterations, (label, function, file suffix, caller): what the eager loop calls;
# a compiled loop shows only the random numbers and the sync, the rest is the compiled step
ITERATION_PARTS = (
    ("evaluate", "evaluate", "path_problem.py", "tensor_iteration"),
    ("  contact count", "contact_count_lanes", "geometry.py", "evaluate"),
    ("  path length", "path_length_lanes", "geometry.py", "evaluate"),
    ("best updates", "update_bests", "swarm.py", "tensor_iteration"),
    ("free-best fold", "fold_free_best", "planner.py", "tensor_iteration"),
    ("swarm move", "move", "swarm.py", "tensor_iteration"),
    ("random numbers", "_uniform", "planner.py", "_run"),
    ("AT sync (.tolist)", "tolist", "~", "_run"),
)


@dataclass(frozen=True)
class Point:
    """One measurement: a dimension's value on a device."""

    dimension: str
    value: int
    device: str
    ms_per_plan: float
    iterations: float
    ms_per_iteration: float
    frames_ok: int
    frames: int


def hyper():
    return hyperparams.load(hyperparams.shipped("paper_sepso_path"))


def measure(config: PlannerConfig, frames) -> tuple[float, float, int]:
    """Mean ms per plan, mean iterations and OK frames of a warmed-up fresh planner on ``frames``."""
    torch._dynamo.reset()  # each point compiles afresh: no recompile limit, no stale guards
    planner = Planner(config, hyper())
    planner.warmup(frames[0][0])
    times, iterations, ok = [], [], 0
    for scene, start, goal in frames:
        t0 = time.perf_counter()
        result = planner.plan(scene, start, goal)
        times.append(time.perf_counter() - t0)
        iterations.append(result.iterations)
        ok += result.ok
    return 1e3 * float(np.mean(times)), float(np.mean(iterations)), ok


def sweeps(base: PlannerConfig, args) -> dict[str, list[tuple[int, PlannerConfig, list]]]:
    """Per dimension: (value, configuration, frames) for each point of ``args``' sweeps."""
    paper = stepped_frames(scenario_io.load("paper"), args.frames)
    scenes = {n: random_scenario(args.seed, n // 2, n - n // 2, MAP_SIZE_M) for n in args.obstacles}
    return {
        "obstacles": [(n, base, stepped_frames(scenes[n], args.frames)) for n in args.obstacles],
        "waypoints": [(w, base.with_changes(waypoints=w), paper) for w in args.waypoints],
        "particles": [(base.groups * n, base.with_changes(particles=n), paper) for n in args.particles],
    }


def run(base: PlannerConfig, devices: list[str], args) -> list[Point]:
    """Measure every point of every sweep on every device."""
    points = []
    for dimension, sweep in sweeps(base, args).items():
        for value, config, frames in sweep:
            for device in devices:
                ms, iters, ok = measure(config.with_changes(device=device), frames)
                points.append(Point(dimension, value, device, ms, iters, ms / max(iters, 1), ok, len(frames)))
                print(f"  {dimension}={value} on {device}: {ms:.1f} ms/plan", file=sys.stderr, flush=True)
    return points


def slope(points: list[Point], attribute: str) -> float:
    """Least-squares slope of log(attribute) against log(value): 1 is linear growth."""
    x = np.log([p.value for p in points])
    y = np.log([getattr(p, attribute) for p in points])
    return float(np.polyfit(x, y, 1)[0])


def format_tables(points: list[Point]) -> str:
    """One table per dimension and device, with the log-log slopes under it."""
    lines = []
    for dimension in dict.fromkeys(p.dimension for p in points):
        for device in dict.fromkeys(p.device for p in points):
            rows = [p for p in points if p.dimension == dimension and p.device == device]
            head = f"{dimension + ' (' + device + ')':<22}{'ms/plan':>10}{'iters':>8}{'ms/iter':>10}{'plans/s':>9}{'ok':>7}"
            lines += [head, "-" * len(head)]
            for p in rows:
                lines.append(f"{p.value:<22}{p.ms_per_plan:>10.2f}{p.iterations:>8.1f}{p.ms_per_iteration:>10.3f}"
                             f"{1e3 / p.ms_per_plan:>9.1f}{f'{p.frames_ok}/{p.frames}':>7}")
            lines.append(f"log-log slope: ms/plan {slope(rows, 'ms_per_plan'):.2f}, "
                         f"ms/iteration {slope(rows, 'ms_per_iteration'):.2f} (1 = linear)\n")
    return "\n".join(lines)


def worse_than_linear(points: list[Point]) -> str:
    """A sentence naming the dimensions whose cost per plan grows with a log-log slope above 1.1."""
    found = []
    for dimension in dict.fromkeys(p.dimension for p in points):
        rows = [p for p in points if p.dimension == dimension and p.device == points[0].device]
        s_plan, s_iter = slope(rows, "ms_per_plan"), slope(rows, "ms_per_iteration")
        if s_plan > 1.1:
            found.append(f"{dimension} (slope {s_plan:.2f} per plan, {s_iter:.2f} per iteration)")
    return ("grows worse than linearly: " + ", ".join(found)) if found else "no dimension grows worse than linearly"


def plot(points: list[Point], path: Path) -> None:
    """Three log-log panels: ms per plan against each dimension, one line per device."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    dimensions = list(dict.fromkeys(p.dimension for p in points))
    fig, axes = plt.subplots(1, len(dimensions), figsize=(4.5 * len(dimensions), 3.8), squeeze=False)
    for ax, dimension in zip(axes[0], dimensions):
        for device in dict.fromkeys(p.device for p in points):
            rows = [p for p in points if p.dimension == dimension and p.device == device]
            ax.loglog([p.value for p in rows], [p.ms_per_plan for p in rows], "o-", label=f"{device} ms/plan")
            ax.loglog([p.value for p in rows], [p.ms_per_iteration for p in rows], "s--", label=f"{device} ms/iter")
        ax.set_xlabel(dimension)
        ax.set_ylabel("ms")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def profile(config: PlannerConfig, frames) -> str:
    """cProfile ``frames`` plans of a warmed-up planner; ms per plan in each phase, as a table."""
    torch._dynamo.reset()
    planner = Planner(config, hyper())
    planner.warmup(frames[0][0])
    profiler = cProfile.Profile()
    profiler.enable()
    for scene, start, goal in frames:
        planner.plan(scene, start, goal)
    profiler.disable()
    stats = pstats.Stats(profiler).stats
    per_plan = 1e3 / len(frames)
    total = cumulative(stats, "plan", "planner.py")[None] * per_plan
    lines = [f"profile: {len(frames)} plans, {config.groups}x{config.particles} particles, W={config.waypoints}, "
             f"compile {config.compile}, {config.torch_device()}: {total:.2f} ms/plan",
             f"{'phase':<28}{'ms/plan':>9}{'share':>8}"]
    for label, name, suffix in PHASES:
        ms = cumulative(stats, name, suffix)[None] * per_plan
        lines.append(f"{label:<28}{ms:>9.3f}{ms / total:>8.1%}")
        if name == "_run":
            lines += iteration_lines(stats, per_plan, ms, total)
    return "\n".join(lines)


def iteration_lines(stats: dict, per_plan: float, run_ms: float, total: float) -> list[str]:
    """Table lines splitting the iteration loop's ``run_ms`` into the parts cProfile sees, then the rest."""
    lines, seen = [], 0.0
    for label, name, suffix, caller in ITERATION_PARTS:
        ms = cumulative(stats, name, suffix).get(caller, 0.0) * per_plan
        if ms > 0:
            lines.append(f"  {label:<26}{ms:>9.3f}{ms / total:>8.1%}")
        seen += 0.0 if label.startswith("  ") else ms
    rest = run_ms - seen
    lines.append(f"  {'rest (compiled step, loop)':<26}{rest:>9.3f}{rest / total:>8.1%}")
    return lines


def cumulative(stats: dict, name: str, suffix: str) -> dict[str | None, float]:
    """Seconds spent in function ``name`` (file ending in ``suffix``; ``~``: a built-in method).

    Keyed by caller name, and under ``None`` in all.
    """
    by_caller: dict[str | None, float] = {None: 0.0}
    for (file, _, func), (_, _, _, ct, callers) in stats.items():
        builtin = suffix == "~" and file == "~" and f"'{name}'" in func
        if builtin or (func == name and file.endswith(suffix)):
            by_caller[None] += ct
            for (_, _, caller), (_, _, _, caller_ct) in callers.items():
                by_caller[caller] = by_caller.get(caller, 0.0) + caller_ct
    return by_caller


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--frames", type=int, default=10, help="timed frames per point (default 10)")
    p.add_argument("--device", default="cpu,cuda" if torch.cuda.is_available() else "cpu",
                   help="comma-separated devices (default cpu, plus cuda when available)")
    p.add_argument("--seed", type=int, default=0, help="planner and random-scene seed")
    p.add_argument("--threads", type=int, default=0, help="torch threads (default: torch's choice)")
    p.add_argument("--no-compile", action="store_true", help="run eagerly (no torch.compile)")
    p.add_argument("--obstacles", type=counts, default=OBSTACLES, help="obstacle counts (default 8,32,128,512)")
    p.add_argument("--waypoints", type=counts, default=WAYPOINTS, help="waypoints W (default 4,8,16,32)")
    p.add_argument("--particles", type=counts, default=PARTICLES,
                   help="particles N per group, G = 8 (default 10,40,160,640,2500: 80 to 20 000 in all)")
    p.add_argument("--out", default="bench/out/scaling", help="folder for scaling.png")
    args = p.parse_args(argv)
    if args.frames < 1:
        p.error("--frames must be >= 1")
    return args


def counts(text: str) -> tuple[int, ...]:
    """A comma-separated list of at least two positive integers (a slope needs two points)."""
    values = tuple(int(v) for v in text.split(","))
    if len(values) < 2 or min(values) < 1:
        raise argparse.ArgumentTypeError(f"need two or more positive integers, got {text!r}")
    return values


def main(argv=None) -> int:
    args = parse_args(argv)
    if args.threads:
        torch.set_num_threads(args.threads)
    devices = args.device.split(",")
    try:
        base = PlannerConfig(device=devices[0], seed=args.seed, compile=not args.no_compile)
        for device in devices[1:]:
            base.with_changes(device=device)
    except ValueError as exc:
        print(f"scaling: {exc}", file=sys.stderr)
        return 2
    print(f"{args.frames} frames per point, compile {base.compile}, devices {devices}, "
          f"{torch.get_num_threads()} torch threads", flush=True)
    points = run(base, devices, args)
    print(format_tables(points))
    print(worse_than_linear(points))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    plot(points, out / "scaling.png")
    print(f"wrote {out / 'scaling.png'}\n")
    print(profile(base, stepped_frames(scenario_io.load("paper"), args.frames)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
