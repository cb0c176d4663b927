#!/usr/bin/env python3
"""The paper's benchmark-function experiments (Tables BFs, standard_bf and large_bf).

BF1-BF4 (Sphere, Rosenbrock, Rastrigin, Griewank) in D = 30 on
[-600, 600]^D with 80 particles and 1400 iterations, one row per function
and algorithm: the final best value over the trials (mean, spread, the
geometric mean the paper's figures show, the median) and the running time.
The float32 swarms reach the optimum of Sphere, Rastrigin and Griewank up
to underflow in some trials; in the geometric mean (as in the evolver's)
values below GEOMEAN_FLOOR (1e-10) count as that, so one such trial does
not make it 0.

    PSO    one group of 80, Table hyper1 (paper_pso), tensor form
    DPPSO  8 groups of 10, Table hyper8 (paper_dtpso), fitness and motion one
           particle at a time (the engine's dppso.move_per_particle)
    DTPSO  8 groups of 10, Table hyper8, tensor form
    SEPSO  8 groups of 10, the table the evolver found for that function
           (config/hyperparams/evolved_<function>.yaml), tensor form

Tensor algorithms run all trials as one batch (a trial is a repeat of the
evolver's batched lower swarm), so their time per trial is the batch's time
divided by the trials; DPPSO runs its trials one after another.
``--large`` is the paper's Table large_bf: N = 16 384 particles (8 groups of
2048; PSO one group), D = 1024, tensor algorithms only (DPPSO would take
hours per iteration budget in Python); ``--iterations`` shortens it, and
the table then also shows the time scaled to 1400 iterations.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
import torch

from sepso_planner.engine import dppso, hyperparams, swarm
from sepso_planner.engine.config import PlannerConfig
from sepso_planner.evolver import lower, problems
from sepso_planner.evolver.objectives import geomean

from benchlib.cli import apply_threads, checked_device

ALGORITHMS = ("PSO", "DPPSO", "DTPSO", "SEPSO")
HYPER = {"PSO": "paper_pso", "DPPSO": "paper_dtpso", "DTPSO": "paper_dtpso"}
PAPER_ITERATIONS = 1400


def table_for(algorithm: str, function: str) -> np.ndarray | None:
    """The ``(G, 6)`` table an algorithm uses on a function, or None if no evolved set is shipped."""
    name = HYPER.get(algorithm, f"evolved_{function}")
    try:
        return hyperparams.load(hyperparams.shipped(name)).table
    except FileNotFoundError:
        return None


def run_tensor(problem, table: np.ndarray, particles: int, trials: int, iterations: int, gen, compile: bool):
    """Final best values ``(trials,)`` and seconds of one batched run of every trial (compiling excluded)."""
    if compile:
        warm = torch.Generator(device=problem.lower.device).manual_seed(0)
        lower.run(problem, table[None], trials, 1, particles, warm, compile)
    t0 = time.perf_counter()
    best = lower.run(problem, table[None], trials, iterations, particles, gen, compile)[0]  # (trials,)
    values = best.double().cpu().numpy()
    return values, time.perf_counter() - t0


def run_per_particle(problem, table: np.ndarray, particles: int, iterations: int, gen) -> float:
    """One DPPSO trial: each particle evaluated and moved on its own; returns the final best value."""
    lo, hi = problem.lower.cpu(), problem.upper.cpu()
    params = swarm.group_params(hyperparams.HyperParams(table), lo, hi)
    g, d = table.shape[0], lo.shape[0]
    x = (lo[:, None, None] + (hi - lo)[:, None, None] * torch.rand((d, g, particles), generator=gen)).numpy()
    v = ((2 * torch.rand((d, g, particles), generator=gen) - 1) * params.v_max * 0.5).numpy()
    state = swarm.init_state(torch.from_numpy(x), torch.from_numpy(v))
    fn = problems.FUNCTIONS[problem.name]
    c, v_max = params.c[:, 0, :, 0].numpy(), params.v_max[:, :, 0].numpy()  # (3, G), (D, G)
    for k in range(iterations):
        f = [[float(fn(state.x[:, i, j])) for j in range(particles)] for i in range(g)]  # one particle at a time
        state = swarm.update_bests(state, torch.tensor(f, dtype=state.x.dtype))
        w = swarm.inertia(params, k, iterations)[0, :, 0].numpy()  # (G,)
        r = torch.rand((3, g, particles), generator=gen).numpy()
        x, v = dppso.move_per_particle(
            state.x.numpy(), state.v.numpy(), state.pbest_x.numpy(), state.gbest_x.numpy(), state.tbest_x.numpy(),
            c, w, r, v_max, lo.numpy(), hi.numpy(),
        )
        state = state._replace(x=torch.from_numpy(x), v=torch.from_numpy(v))
    return float(state.tbest_f)


def summarise(function: str, algorithm: str, values: np.ndarray, seconds: float, trials: int, iterations: int) -> dict:
    return {
        "function": function,
        "algorithm": algorithm,
        "trials": int(trials),
        "iterations": int(iterations),
        "mean": float(values.mean()),
        "std": float(values.std()),
        "geomean": float(geomean(torch.as_tensor(values), dim=0)),
        "median": float(np.median(values)),
        "min": float(values.min()),
        "max": float(values.max()),
        "seconds_total": float(seconds),
        "seconds_per_trial": float(seconds / trials),
        "seconds_per_1400": float(seconds / trials * PAPER_ITERATIONS / iterations),
    }


def run_one(function: str, algorithm: str, args, device) -> dict | None:
    """One table row, or None when the algorithm has no table for this function."""
    table = table_for(algorithm, function)
    if table is None:
        print(f"  {algorithm} on {function}: no evolved_{function}.yaml shipped, skipped", file=sys.stderr)
        return None
    problem = problems.benchmark(function, args.dims, device=device)
    n = args.particles // table.shape[0]  # every algorithm has the same particles in all
    gen = torch.Generator(device=device)
    gen.manual_seed(args.seed)
    if algorithm == "DPPSO":
        cpu_gen = torch.Generator().manual_seed(args.seed)
        t0 = time.perf_counter()
        trials = range(args.dppso_trials)
        values = np.array([run_per_particle(problem, table, n, args.iterations, cpu_gen) for _ in trials])
        return summarise(function, algorithm, values, time.perf_counter() - t0, args.dppso_trials, args.iterations)
    values, seconds = run_tensor(problem, table, n, args.trials, args.iterations, gen, args.compile)
    return summarise(function, algorithm, values, seconds, args.trials, args.iterations)


def format_table(rows: list[dict]) -> str:
    head = (f"{'function':<11}{'algorithm':<10}{'trials':>7}{'mean':>11}{'std':>11}{'geomean':>11}{'median':>11}"
            f"{'min':>11}{'max':>11}{'s/trial':>9}{'s/1400 it':>10}")
    lines = [head, "-" * len(head)]
    for r in rows:
        lines.append(
            f"{r['function']:<11}{r['algorithm']:<10}{r['trials']:>7}{r['mean']:>11.4g}{r['std']:>11.3g}"
            f"{r['geomean']:>11.4g}{r['median']:>11.4g}{r['min']:>11.4g}{r['max']:>11.4g}{r['seconds_per_trial']:>9.3f}"
            f"{r['seconds_per_1400']:>10.2f}"
        )
    return "\n".join(lines)


def _names(text: str, choices, what: str, p) -> list[str]:
    names = [s.strip() for s in text.split(",") if s.strip()]
    unknown = [n for n in names if n not in choices]
    if unknown or not names:
        p.error(f"unknown {what} {unknown}; choose from {list(choices)}")
    return names


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--functions", default=",".join(problems.FUNCTIONS), help="comma-separated subset")
    p.add_argument("--algorithms", default=",".join(ALGORITHMS), help="comma-separated subset")
    p.add_argument("--trials", type=int, default=50, help="trials per tensor algorithm (default 50)")
    p.add_argument("--dppso-trials", type=int, default=2, help="trials of the slow per-particle DPPSO (default 2)")
    p.add_argument("--iterations", type=int, default=PAPER_ITERATIONS, help="iterations per trial (default 1400)")
    p.add_argument("--large", action="store_true", help="Table large_bf: N = 16384, D = 1024, tensor algorithms")
    p.add_argument("--device", default="auto", help="cpu, cuda or auto (default auto)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--threads", type=int, default=0, help="torch threads (default: torch's choice)")
    p.add_argument("--compile", action="store_true", help="torch.compile the tensor iteration (start-up cost)")
    p.add_argument("--json", metavar="PATH", help="also write the rows as JSON")
    args = p.parse_args(argv)
    args.function_list = _names(args.functions, problems.FUNCTIONS, "function(s)", p)
    args.algorithm_list = _names(args.algorithms, ALGORITHMS, "algorithm(s)", p)
    if min(args.trials, args.dppso_trials, args.iterations) < 1 or args.threads < 0:
        p.error("--trials, --dppso-trials and --iterations must be >= 1, --threads >= 0")
    args.dims, args.particles = (1024, 16384) if args.large else (30, 80)
    if args.large:
        args.algorithm_list = [a for a in args.algorithm_list if a != "DPPSO"]
    checked_device(p, args.device)
    return args


def main(argv=None) -> int:
    args = parse_args(argv)
    apply_threads(args)
    device = PlannerConfig(device=args.device).torch_device()
    print(f"D={args.dims}, {args.particles} particles, {args.iterations} iterations, device {device}, "
          f"{torch.get_num_threads()} torch threads", flush=True)
    rows = []
    for function in args.function_list:
        for algorithm in args.algorithm_list:
            row = run_one(function, algorithm, args, device)
            if row is not None:
                rows.append(row)
                print(f"  {function} {algorithm}: done in {row['seconds_total']:.1f} s", file=sys.stderr, flush=True)
    print(format_table(rows))
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
