#!/usr/bin/env python3
"""Plan-rate benchmark on the paper's dynamic scene (the paper's Table ppresult).

Runs the ``paper`` scenario for N frames (1 s of motion per frame, as in the
paper) through each planner variant with the same seed, and prints one row
per variant: mean length of the collision-free paths, ms per frame,
iterations per frame, plans/s, and how many returned paths are
collision-free by the engine's exact check and, independently, by shapely.
SEPSO (PI, AT and the polish) is warm: compiled, and seeded from the last
frame; DTPSO, DPPSO and PSO run as the paper ran them, without PI, AT or
the polish.  Compile/warm-up time is excluded (start-up).
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import dataclass

import numpy as np
import torch

from sepso_planner.engine import hyperparams
from sepso_planner.engine.config import PlannerConfig
from sepso_planner.engine.dppso import per_particle_iteration
from sepso_planner.engine.planner import Planner
from sepso_sim import scenario as scenario_io

from benchlib.cli import add_run_args, apply_threads, write_json
from sepso_sim.frames import stepped_frames
from sepso_planner.demo.shapely_check import path_collides


STAGES = ("check", "route", "setup", "iterations", "finish")  # Planner.plan's stages, in order


@dataclass(frozen=True)
class Variant:
    """One row of the table: a hyper-parameter set and the switches that differ."""

    name: str
    hyper: str
    use_pi: bool = True
    use_at: bool = True
    per_particle: bool = False
    shortcut: bool = True  # the polish of the answer (not the paper's: off for its baselines)


VARIANTS = {
    v.name: v
    for v in (
        Variant("SEPSO", "paper_sepso_path"),
        Variant("SEPSO_noAT", "paper_sepso_path", use_at=False),
        Variant("SEPSO_noPI", "paper_sepso_path", use_pi=False),
        Variant("DTPSO", "paper_dtpso", use_pi=False, use_at=False, shortcut=False),  # as the paper ran them
        Variant("DPPSO", "paper_dtpso", use_pi=False, use_at=False, per_particle=True, shortcut=False),
        Variant("PSO", "paper_pso", use_pi=False, use_at=False, shortcut=False),
    )
}


def make_planner(variant: Variant, base: PlannerConfig) -> Planner:
    """A planner for ``variant``; PSO keeps the particle count in one group."""
    hp = hyperparams.load(hyperparams.shipped(variant.hyper))
    groups, particles = base.groups, base.particles
    if hp.groups == 1:
        groups, particles = 1, base.groups * base.particles
    cfg = base.with_changes(
        groups=groups, particles=particles, use_pi=variant.use_pi, use_at=variant.use_at, shortcut=variant.shortcut,
        compile=base.compile and not variant.per_particle,
    )
    return Planner(cfg, hp, iteration=per_particle_iteration if variant.per_particle else None)


def run_variant(variant: Variant, base: PlannerConfig, frames, passes: int = 1) -> dict:
    """Plan every frame ``passes`` times with one warmed planner, reseeded before each pass, and summarise.

    Every pass plans the same paths (the stream is reseeded and no time
    limit is on), so passes differ only in time: the row is the median
    pass's by plans/s, with each pass's plans/s beside it (a VM whose speed
    drifts within minutes still gives one figure).
    """
    planner = make_planner(variant, base)
    planner.warmup(frames[0][0])
    rows = []
    for _ in range(passes):
        planner.reset(base.seed)
        rows.append(plan_frames(planner, frames))
    if any(r["lengths"] != rows[0]["lengths"] for r in rows):
        raise RuntimeError(f"{variant.name}: the passes planned different paths")
    rates = [r["plans_per_s"] for r in rows]
    median = sorted(rows, key=lambda r: r["plans_per_s"])[(passes - 1) // 2]
    row = dict(median, variant=variant.name, plans_per_s_by_pass=rates)
    del row["lengths"]
    return row


def plan_frames(planner: Planner, frames) -> dict:
    """One pass over ``frames``: lengths, times, iterations, stages and the independent collision check."""
    lengths, times, iters, free, free_shapely, stages, picks, free_flags = [], [], [], 0, 0, [], [], []
    for scene, start, goal in frames:
        result = planner.plan(scene, start, goal)
        stages.append(result.stages)
        picks.append(result.polished_from)
        lengths.append(result.length)
        times.append(result.elapsed_s)
        iters.append(result.iterations)
        free += bool(result.collision_free)
        free_flags.append(bool(result.collision_free))
        polygons = [o.polygon for o in scene.obstacles]
        free_shapely += result.waypoints.size > 0 and not path_collides(result.waypoints, polygons, scene.robot_radius)
    total = float(np.sum(times))
    free_lengths = [length for length, ok in zip(lengths, free_flags) if ok]
    return {
        "lengths": lengths,
        "frames": len(frames),
        "mean_length_m": float(np.mean(free_lengths)) if free_lengths else float("nan"),  # collision-free paths only
        "frames_colliding": len(frames) - int(free),
        "ms_per_frame": 1e3 * total / len(frames),
        "iterations_per_frame": float(np.mean(iters)),
        "plans_per_s": len(frames) / total,
        "frames_collision_free": int(free),
        "frames_collision_free_shapely": int(free_shapely),
        "device": str(planner.device),
        "torch_threads": torch.get_num_threads(),
        "stage_ms": {name: 1e3 * float(np.mean([st.get(name, 0.0) for st in stages])) for name in STAGES},
        "polish_picks": polish_picks(picks),
    }


def polish_picks(picks: list[int]) -> dict:
    """How often the answer came from the best free particle, a group's best, or no polish; and how often from
    each candidate (``by_candidate[0]`` the best free particle, ``[g]`` group g's best)."""
    return {"best_free": picks.count(0), "group_best": sum(p >= 1 for p in picks), "none": picks.count(-1),
            "by_candidate": [picks.count(i) for i in range(max(picks, default=-1) + 1)]}


def format_profile(rows: list[dict]) -> str:
    """Mean milliseconds per plan in each stage of ``Planner.plan``, per iteration, and what the polish picked."""
    head = (f"{'variant':<12}" + "".join(f"{name:>12}" for name in STAGES) + f"{'per iter':>10}{'total':>9}"
            f"{'  polish picks: free best / group best / none':<46}")
    lines = [head, "-" * len(head)]
    for r in rows:
        ms, picks = r["stage_ms"], r["polish_picks"]
        per_iteration = ms["iterations"] / r["iterations_per_frame"] if r["iterations_per_frame"] else float("nan")
        lines.append(f"{r['variant']:<12}" + "".join(f"{ms[name]:>12.3f}" for name in STAGES)
                     + f"{per_iteration:>10.3f}{sum(ms.values()):>9.3f}"
                     + f"  {picks['best_free']} / {picks['group_best']} / {picks['none']}")
    lines += [f"{r['variant']:<12}polish wins by candidate (free best, then group 1, 2, ...): "
              + " ".join(map(str, r["polish_picks"]["by_candidate"])) for r in rows if r["polish_picks"]["by_candidate"]]
    return "\n".join(lines)


def format_table(rows: list[dict]) -> str:
    """The rows as a fixed-width text table."""
    head = f"{'variant':<12}{'frames':>7}{'length m':>10}{'ms/frame':>10}{'iter/frame':>11}{'plans/s':>9}{'free':>6}{'free(shapely)':>14}"
    lines = [head, "-" * len(head)]
    for r in rows:
        lines.append(
            f"{r['variant']:<12}{r['frames']:>7}{r['mean_length_m']:>10.3f}{r['ms_per_frame']:>10.2f}"
            f"{r['iterations_per_frame']:>11.1f}{r['plans_per_s']:>9.1f}{r['frames_collision_free']:>6}"
            f"{r['frames_collision_free_shapely']:>14}"
        )
    return "\n".join(lines)


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--frames", type=int, default=100, help="frames per variant (default 100)")
    p.add_argument("--dppso-frames", type=int, default=3,
                   help="frames for the particle-by-particle DPPSO baseline, which is ~100x slower (default 3)")
    p.add_argument("--variants", default=",".join(VARIANTS), help=f"comma-separated subset of {','.join(VARIANTS)}")
    p.add_argument("--scenario", default="paper", help="scenario name or YAML path (default paper)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--profile", action="store_true", help="also print the mean ms of each stage of a plan")
    p.add_argument("--passes", type=int, default=1,
                   help="plan the frames this many times per variant (the same paths each pass); ms/frame and "
                        "plans/s are the median pass's, and each pass's plans/s is printed (default 1)")
    p.add_argument("--at-read-every", type=int, default=0,
                   help="read AT's on-device test back every K iterations (default 0: 8 on CUDA, 1 on the CPU); "
                        "on a GPU, compare --at-read-every 1 with 8: the same iterations per plan, fewer stalls")
    add_run_args(p)
    args = p.parse_args(argv)
    unknown = [v for v in args.variants.split(",") if v not in VARIANTS]
    if unknown:
        p.error(f"unknown variant(s) {unknown}; choose from {list(VARIANTS)}")
    if args.frames < 1 or args.dppso_frames < 1 or args.passes < 1 or args.at_read_every < 0:
        p.error("--frames, --dppso-frames and --passes must be >= 1 and --at-read-every >= 0")
    return args


def main(argv=None) -> int:
    args = parse_args(argv)
    apply_threads(args)
    try:
        base = PlannerConfig(device=args.device, seed=args.seed, compile=not args.no_compile,
                             at_read_every=args.at_read_every)
        frames = stepped_frames(scenario_io.load(args.scenario), max(args.frames, args.dppso_frames))
    except ValueError as exc:
        print(f"plan_rate: {exc}", file=sys.stderr)
        return 2
    print(f"scenario {args.scenario}: {len(frames[0][0].obstacles)} obstacles, "
          f"G={base.groups} N={base.particles} W={base.waypoints}, device {base.torch_device()}, "
          f"{torch.get_num_threads()} torch threads", flush=True)
    rows = []
    for name in args.variants.split(","):
        v = VARIANTS[name]
        n = args.dppso_frames if v.per_particle else args.frames
        t0 = time.perf_counter()
        rows.append(run_variant(v, base, frames[:n], 1 if v.per_particle else args.passes))
        print(f"  {name}: done in {time.perf_counter() - t0:.1f} s", file=sys.stderr, flush=True)
    print(format_table(rows))
    if args.passes > 1:
        print("\n".join(f"{r['variant']:<12}plans/s by pass: " + " ".join(f"{x:.1f}" for x in r["plans_per_s_by_pass"])
                        for r in rows if len(r["plans_per_s_by_pass"]) > 1))
    if args.profile:
        print(format_profile(rows))
    write_json(rows, args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
