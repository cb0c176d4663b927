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

``--backend ray --workers 1,2`` measures the evolver's backends instead: the
same candidates cut into ``--chunks`` chunks (as ``evolve`` scores them),
on the local backend with W torch threads and on a local Ray cluster of W
workers of one thread each, in alternating rounds in one invocation so that
a shared CPU weighs on both alike; the scores must agree exactly.  It also
prints what a chunk costs to ship (bytes each way, the objective's bytes
put once, the round trip of a task that does nothing with them) and, from
those measurements, a model of the speed-up with more workers.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path

import numpy as np
import torch

from sepso_planner.engine.config import PlannerConfig
from sepso_planner.evolver import lower, problems
from sepso_planner.evolver.backends import LocalBackend
from sepso_planner.evolver.chunks import Evaluator, chunk_bounds
from sepso_planner.evolver.objectives import LFVObjective
from sepso_planner.evolver.streams import LOWER_STREAM, generator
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


def alternating_rounds(local: Evaluator, on_ray: Evaluator, tables, rounds: int, seed: int) -> dict:
    """Seconds of each of ``rounds`` evaluations on each, alternating, after two warm-up rounds; whether all
    scores agree.  Rates come from the median round: on a shared CPU one round can stall far beyond the rest."""
    seconds, agree = {"local": [], "ray": []}, True
    for r in range(-2, rounds):
        entropy = (seed, r + 2, LOWER_STREAM)
        (a, t_local), (b, t_ray) = timed(lambda: local.evaluate(tables, entropy)), timed(lambda: on_ray.evaluate(tables, entropy))
        agree &= bool(np.array_equal(a.parts, b.parts))
        if r >= 0:
            seconds["local"].append(t_local)
            seconds["ray"].append(t_ray)
    return {"seconds": seconds, "agree": agree, "evaluations": a.evaluations}


def ship_cost(objective, tables, chunks: int, calls: int = 20) -> dict:
    """What one chunk's task moves (bytes each way), the objective's bytes (put once) and an empty task's round trip."""
    import ray
    from ray import cloudpickle

    chunk, entropy = tables[slice(*chunk_bounds(len(tables), chunks)[0])], (0, 0, LOWER_STREAM, 0, 0)
    scores = objective.evaluate(chunk, generator(*entropy))
    receive = ray.remote(num_cpus=1)(lambda objective, tables, entropy, device, threads: None)
    ref = ray.put(objective)
    ray.get([receive.remote(ref, chunk, entropy, "cpu", 1) for _ in range(4)])  # workers up
    t0 = time.perf_counter()
    for _ in range(calls):
        ray.get(receive.remote(ref, chunk, entropy, "cpu", 1))
    return {
        "chunk_candidates": len(chunk),
        "task_bytes": len(cloudpickle.dumps((chunk, entropy, "cpu", 1))),
        "result_bytes": len(cloudpickle.dumps(scores)),
        "objective_bytes": len(cloudpickle.dumps(objective)),
        "round_trip_ms": 1e3 * (time.perf_counter() - t0) / calls,
    }


def compare_backends(problem, tables, args) -> list[dict]:
    """Per worker count W: evaluations/s of the local backend at W threads and of a local Ray cluster of W workers."""
    from sepso_planner.evolver.ray_backend import RayBackend

    objective = LFVObjective(problem, args.particles, args.iterations, args.repeats, not args.no_compile)
    rows, before = [], torch.get_num_threads()
    for w in args.worker_counts:
        torch.set_num_threads(w)
        local = Evaluator((objective,), (args.problem,), LocalBackend(), args.chunks)
        with RayBackend(workers=w, threads=1) as backend:
            run = alternating_rounds(local, Evaluator((objective,), (args.problem,), backend, args.chunks), tables,
                                     args.rounds, args.seed)
            ship = ship_cost(objective, tables, args.chunks)
        rates = {k: run["evaluations"] / float(np.median(t)) for k, t in run["seconds"].items()}
        rows.append({"workers": w, "local_threads": w, "evals_per_s_local": rates["local"],
                     "evals_per_s_ray": rates["ray"], "ray_over_local": rates["ray"] / rates["local"],
                     "scores_agree": run["agree"], "seconds": run["seconds"], **ship})
        print(f"  {w} worker(s), seconds per round: local {np.round(run['seconds']['local'], 3).tolist()}, "
              f"ray {np.round(run['seconds']['ray'], 3).tolist()}", file=sys.stderr, flush=True)
    torch.set_num_threads(before)
    return rows


def speedup_model(chunk_s: float, round_trip_s: float, chunks: int, workers=(1, 2, 4, 8, 16, 32)) -> dict:
    """Modelled, not measured: an evaluation takes ceil(C / W) chunk times plus a round trip; speed-up over W = 1."""
    one = chunks * chunk_s + round_trip_s
    return {w: one / (math.ceil(chunks / w) * chunk_s + round_trip_s) for w in workers}


def print_backends(rows: list[dict], args) -> None:
    print(f"evaluations/s of the median of {args.rounds} rounds; local at W threads, ray at W workers x 1 thread")
    print(f"{'workers':>7}{'local evals/s':>15}{'ray evals/s':>13}{'ray/local':>11}{'same scores':>13}")
    for r in rows:
        print(f"{r['workers']:>7}{r['evals_per_s_local']:>15.4g}{r['evals_per_s_ray']:>13.4g}"
              f"{r['ray_over_local']:>11.3f}{str(r['scores_agree']):>13}")
    r = rows[0]
    chunk_s = float(np.median(r["seconds"]["local"])) / args.chunks  # one chunk at the first row's threads
    print(f"a chunk ({r['chunk_candidates']} candidates) ships {r['task_bytes']} B of tables and seeds and returns "
          f"{r['result_bytes']} B; its part's objective ({r['objective_bytes']} B) is put once; an empty task with "
          f"them takes {r['round_trip_ms']:.2f} ms there and back, {100 * r['round_trip_ms'] / 1e3 / chunk_s:.2g} % "
          f"of a chunk's {1e3 * chunk_s:.0f} ms at {r['local_threads']} thread(s)")
    model = speedup_model(chunk_s, r["round_trip_ms"] / 1e3, args.chunks)
    print(f"model (not measured), speed-up over 1 worker with {args.chunks} chunks per evaluation: "
          + ", ".join(f"{w} workers {s:.2f}x" for w, s in model.items()))
    print(f"niceness {os.nice(0)}, load average {os.getloadavg()[0]:.2f} at the end (the CPU may be shared)")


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
    p.add_argument("--backend", choices=("local", "ray"), default="local", help="local: batched against "
                   "sequential (default); ray: the local backend against a local Ray cluster, chunk by chunk")
    p.add_argument("--workers", default="1,2", help="--backend ray: worker counts to compare (default 1,2)")
    p.add_argument("--chunks", type=int, default=8, help="--backend ray: chunks per evaluation (default 8)")
    p.add_argument("--rounds", type=int, default=3, help="--backend ray: timed evaluations each (default 3)")
    p.add_argument("--no-compile", action="store_true", help="--backend ray: run the lower swarms eagerly")
    p.add_argument("--json", metavar="PATH", help="also write the result as JSON")
    args = p.parse_args(argv)
    try:
        args.worker_counts = [int(w) for w in args.workers.split(",")]
    except ValueError:
        p.error(f"--workers: expected comma-separated integers, got {args.workers!r}")
    if min(args.worker_counts + [args.chunks, args.rounds]) < 1:
        p.error("--workers, --chunks and --rounds must be >= 1")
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
    if args.backend == "ray":
        rows = compare_backends(problem, tables, args)
        print_backends(rows, args)
        if args.json:
            Path(args.json).write_text(json.dumps({"backend_rows": rows, "chunks": args.chunks}, indent=2))
        return 0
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
