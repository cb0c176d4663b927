#!/usr/bin/env python3
"""Throughput of the evolver's batched lower swarms against one candidate at a time.

Scores the same H candidate tables (the paper's sizes by default: 80
candidates, each 8 groups × 10 particles on a 30-D benchmark function) two
ways on the same device: all candidates' lower swarms as one tensor batch
(:func:`sepso_planner.evolver.lower.run`, as the evolver does), and the
authors' way, a Python loop over candidates each running its own tensor
lower swarm.  Both draw the same random numbers, so both compute the same
evaluations and LFVs; the table gives lower-swarm evaluations per second
for each, eager and compiled (``torch.compile``; start-up excluded), and the
headline speed-up is the evolver's default (batched, compiled) over the
authors' way (sequential, eager).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
import torch

from sepso_planner.engine.config import PlannerConfig
from sepso_planner.evolver import lower, problems
from sepso_planner.evolver.upper import search_box

from benchlib.cli import apply_threads, checked_device


def candidate_tables(count: int, groups: int, seed: int) -> np.ndarray:
    """``count`` random tables ``(H, G, 6)`` from the upper swarm's search box."""
    lo, hi = (t.numpy().reshape(groups, 6) for t in search_box(groups))
    return np.random.default_rng(seed).uniform(lo, hi, size=(count, groups, 6))


def timed(fn) -> tuple[torch.Tensor, float]:
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def batched(problem, tables, args, compile: bool) -> torch.Tensor:
    gen = torch.Generator(device=problem.lower.device).manual_seed(args.seed)
    return lower.run(problem, tables, args.repeats, args.iterations, args.particles, gen, compile)


def sequential(problem, tables, args, compile: bool) -> torch.Tensor:
    """One candidate at a time, each from the same seed (so with the draws the batch shares)."""
    return torch.cat([batched(problem, tables[h:h + 1], args, compile) for h in range(len(tables))])


def measure(problem, tables, args) -> dict:
    """Evaluations per second of every mode; each is warmed up (compiled) on a short run first."""
    evaluations = tables.shape[0] * args.repeats * tables.shape[1] * args.particles * args.iterations
    short = argparse.Namespace(**{**vars(args), "iterations": 2})
    rates, lfv = {}, {}
    for compile in (False, True):
        for name, fn in (("batched", batched), ("sequential", sequential)):
            fn(problem, tables[:1] if name == "sequential" else tables, short, compile)  # warm-up
            key = f"{name}_{'compiled' if compile else 'eager'}"
            lfv[key], seconds = timed(lambda: fn(problem, tables, args, compile))
            rates[key] = evaluations / seconds
            print(f"  {key}: {seconds:.2f} s", file=sys.stderr, flush=True)
    agree = torch.allclose(lfv["batched_eager"], lfv["sequential_eager"], rtol=1e-5, atol=1e-6)
    return {"rates": rates, "eager_lfv_agree": bool(agree), "evaluations": evaluations}


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--problem", choices=sorted(problems.FUNCTIONS), default="sphere")
    p.add_argument("--candidates", type=int, default=80, help="H (default 80, the paper's 8 × 10)")
    p.add_argument("--repeats", type=int, default=1, help="K runs per candidate (default 1)")
    p.add_argument("--groups", type=int, default=8)
    p.add_argument("--particles", type=int, default=10, help="per group (default 10)")
    p.add_argument("--dims", type=int, default=30)
    p.add_argument("--iterations", type=int, default=100, help="lower iterations per run (default 100)")
    p.add_argument("--device", default="auto", help="cpu, cuda or auto (default auto)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--threads", type=int, default=0, help="torch threads (default: torch's choice)")
    p.add_argument("--json", metavar="PATH", help="also write the result as JSON")
    args = p.parse_args(argv)
    if min(args.candidates, args.repeats, args.groups, args.particles, args.dims, args.iterations) < 1:
        p.error("sizes and --iterations must be >= 1")
    if args.threads < 0:
        p.error("--threads must be >= 0")
    checked_device(p, args.device)
    return args


def main(argv=None) -> int:
    args = parse_args(argv)
    apply_threads(args)
    device = PlannerConfig(device=args.device).torch_device()
    problem = problems.benchmark(args.problem, args.dims, device=device)
    tables = candidate_tables(args.candidates, args.groups, args.seed)
    print(f"{args.problem} D={args.dims}: {args.candidates} candidates × {args.repeats} repeats × "
          f"{args.groups} groups × {args.particles} particles, {args.iterations} iterations, device {device}, "
          f"{torch.get_num_threads()} torch threads", flush=True)
    m = measure(problem, tables, args)
    rates = m["rates"]
    for key, rate in rates.items():
        print(f"{key:<22}{rate:>14.4g} evaluations/s")
    result = {
        "candidates": args.candidates,
        "evals_per_s_batched": rates["batched_compiled"],
        "evals_per_s_sequential": rates["sequential_eager"],
        "speedup": rates["batched_compiled"] / rates["sequential_eager"],
        "device": str(device),
        "modes_evals_per_s": rates,
        "speedup_same_mode": {m_: rates[f"batched_{m_}"] / rates[f"sequential_{m_}"] for m_ in ("eager", "compiled")},
        "eager_lfv_agree": m["eager_lfv_agree"],
        "torch_threads": torch.get_num_threads(),
        "problem": args.problem, "repeats": args.repeats, "groups": args.groups,
        "particles": args.particles, "dims": args.dims, "iterations": args.iterations,
    }
    print(f"speed-up (batched compiled over sequential eager, the authors' way): {result['speedup']:.1f}x; "
          f"same mode: eager {result['speedup_same_mode']['eager']:.1f}x, "
          f"compiled {result['speedup_same_mode']['compiled']:.1f}x; eager LFVs agree: {m['eager_lfv_agree']}")
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
