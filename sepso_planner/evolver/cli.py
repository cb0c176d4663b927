"""``evolve``: evolve a hyper-parameter table offline and write it as a planner YAML file.

    ros2 run sepso_planner evolve --problem path --scenario paper crowded:frames=10 --evolutions 40 \\
        --candidates-per-group 2 --holdout depot seeds=1000,1001 --out config/hyperparams/my_path.yaml

Point the planner's ``hyperparams_file`` at the result.  Beside it, under
``--log-dir`` (default ``log/evolve/<name>``), go ``history.csv`` (the best
score per evolution, and the best table's score on each scenario),
``curve.png`` (the paper's Fig. SE_curves) and ``checkpoint.pt`` (every
``--checkpoint-every`` evolutions and on exit); ``--resume`` continues from
the checkpoint, Ctrl-C saves what the run has and exits with 130.  The
candidates are scored in ``--chunks`` chunks per scenario, here one after
another or with ``--backend ray`` on a Ray cluster's workers; the backend
does not change the result.  ROS arguments (``--ros-args ... [--]``) are
ignored.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import sys
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

import sepso_planner
from sepso_planner.engine import hyperparams
from sepso_planner.engine.config import PlannerConfig
from sepso_planner.engine.hyperparams import HyperParams

from . import holdout, problems, scenarios
from .backends import BACKENDS, open_backend
from .chunks import Evaluator
from .objectives import LFVObjective
from .streams import INIT_STREAM, generator
from .upper import UpperSwarm
from .workflow import Workflow, load_checkpoint, save_checkpoint

PROBLEMS = ("path", *problems.FUNCTIONS)
# The settings that define a run: stored in checkpoints and YAML metadata; a resumed
# run must share them all but those in RESUME_MAY_CHANGE.  The backend is not one:
# it does not change the result.
RUN_KEYS = (
    "problem", "objective", "scenario", "frames", "frame_step", "frame", "candidates_per_group", "repeats",
    "aggregate", "iterations", "final_repeats", "groups", "particles", "dims", "seed", "init",
    "iteration_weight", "no_path_penalty", "evolutions", "chunks", "holdout",
)
RESUME_MAY_CHANGE = ("evolutions", "final_repeats", "holdout")


def strip_ros_args(argv: list[str]) -> list[str]:
    """``argv`` without ROS sections: from each ``--ros-args`` up to and including the next ``--``."""
    out, in_ros = [], False
    for arg in argv:
        if arg == "--ros-args":
            in_ros = True
        elif in_ros and arg == "--":
            in_ros = False
        elif not in_ros:
            out.append(arg)
    return out


def _positive(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {value}")
    return value


def _non_negative_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not np.isfinite(value) or value < 0:
        raise argparse.ArgumentTypeError(f"expected a finite number >= 0, got {text}")
    return value


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="evolve", description=__doc__.split("\n\n")[0])
    a = p.add_argument
    a("--problem", choices=PROBLEMS, default="path", help="what the lower swarm minimises (default path)")
    a("--objective", choices=("lfv", "episode"), help="lfv: lowest fitness after T iterations on one instance; "
      "episode (path only): a dynamic episode with PI and AT (default: episode for path, lfv otherwise)")
    a("--scenario", nargs="+", default=["paper"], metavar="SPEC", help="--problem path: the scenarios a score "
      "is the mean over, each NAME_OR_YAML[:frames=F][:step=S][:repeats=K][:frame=I][:waypoints=W][:radius=R], "
      "unnamed keys from --frames, --frame-step, --repeats, --frame; W and R from the scenario's kind (a map: 16 "
      "and the node's 0.08 m; else 8 and a point robot) (default paper)")
    a("--holdout", nargs="+", metavar="SPEC", help="--problem path: scenarios (specs as --scenario's) and "
      f"seeds=S1,S2,... scored only at the end, the result beside {holdout.REFERENCE}; without scenarios the "
      f"--scenario ones, without seeds the planner seeds {','.join(map(str, holdout.DEFAULT_SEEDS))}")
    a("--frames", type=_positive, default=20, help="episode frames (default 20)")
    a("--frame-step", type=_positive, default=1, help="episode: plan every N-th frame, so 30 frames with "
      "step 3 span the paper's 100-frame run (default 1)")
    a("--frame", type=int, default=0, help="the frame --objective lfv uses on a scenario (default 0)")
    a("--evolutions", type=_positive, default=50, help="upper iterations in all (default 50)")
    a("--candidates-per-group", type=_positive, default=10, help="upper particles per upper group M; "
      "H = 8·M candidates per evolution (default 10, the paper's 80)")
    a("--repeats", type=_positive, default=1, help="independent lower runs K per candidate (default 1)")
    a("--aggregate", choices=("mean", "geomean"), default="mean",
      help="lfv: how the K repeats' LFVs combine into a score (default mean)")
    a("--iterations", type=_positive, help="lower iterations T for lfv (default 1400 for functions, "
      "the planner's 30 without AT for path)")
    a("--groups", type=_positive, default=8, help="lower groups G (default 8)")
    a("--particles", type=_positive, help="lower particles per group (default 10 for functions, 170 for path)")
    a("--dims", type=_positive, default=30, help="benchmark-function dimension (default 30)")
    a("--iteration-weight", type=_non_negative_float, default=0.005, help="episode: metres per iteration per frame")
    a("--no-path-penalty", type=_non_negative_float, default=10.0, help="episode: metres per frame without a free path")
    a("--final-repeats", type=int, default=0, help="after the run, re-score every upper particle's best with this "
      "many fresh repeats and keep the best by that (default 0: keep the best score seen)")
    a("--init", default="paper_dtpso", help="shipped set name or YAML path that starts as candidate 0, "
      "or 'none' (default paper_dtpso)")
    a("--device", default="auto", help="cpu, cuda, cuda:N or auto (default auto: CUDA when present)")
    a("--seed", type=int, default=0, help="run seed (default 0)")
    a("--out", required=True, type=Path, help="the YAML file to write, e.g. config/hyperparams/evolved_path.yaml")
    a("--log-dir", type=Path, help="history.csv, curve.png and checkpoint.pt (default log/evolve/<out name>)")
    a("--checkpoint-every", type=_positive, default=5, help="evolutions between checkpoints (default 5)")
    a("--resume", action="store_true", help="continue from the checkpoint in --log-dir")
    a("--chunks", type=_positive, default=8, help="chunks the candidates are cut into per scenario, each one "
      "batched run on its own random stream; a run setting (default 8)")
    a("--backend", choices=BACKENDS, default="local", help="local: the chunks one after another here; ray: as "
      "tasks on a Ray cluster's workers (default local)")
    a("--address", help="--backend ray: the cluster to use (HEAD:6379 or auto; default: start a local one)")
    a("--workers", type=_positive, help="--backend ray without --address: the local cluster's workers "
      "(default: CPU cores / threads)")
    a("--max-retries", type=int, default=3, help="--backend ray: reruns of a chunk whose worker died (default 3)")
    a("--threads", type=int, default=0, help="torch CPU threads of this process (local) or of each Ray task "
      "(default: torch's choice here, 1 per Ray task)")
    a("--no-compile", action="store_true", help="run the lower swarms eagerly (no torch.compile)")
    return p


def parse_args(argv=None) -> argparse.Namespace:
    p = build_parser()
    args = p.parse_args(strip_ros_args(list(sys.argv[1:] if argv is None else argv)))
    path = args.problem == "path"
    args.objective = args.objective or ("episode" if path else "lfv")
    if args.objective == "episode" and not path:
        p.error("--objective episode needs --problem path")
    if min(args.seed, args.threads, args.final_repeats, args.max_retries) < 0:
        p.error("--seed, --threads, --final-repeats and --max-retries must be >= 0")
    if args.frame < 0:
        p.error("--frame must be >= 0")
    if args.backend != "ray" and (args.address or args.workers):
        p.error("--address and --workers need --backend ray")
    if args.address and args.workers:
        p.error("--workers sizes a local cluster; with --address the cluster has its own")
    try:
        _parse_parts(args, path)
    except ValueError as exc:
        p.error(str(exc))
    args.particles = args.particles or (170 if path else 10)
    args.iterations = args.iterations or (30 if path else 1400)
    args.log_dir = args.log_dir or Path("log") / "evolve" / args.out.stem
    try:
        PlannerConfig(device=args.device)
    except ValueError as exc:
        p.error(str(exc))
    if args.init != "none":
        try:
            args.init_table = _load_init(args.init, args.groups)
        except (ValueError, FileNotFoundError) as exc:
            p.error(f"--init: {exc}")
    else:
        args.init_table = None
    return args


def _parse_parts(args, path: bool) -> None:
    """``args.parts`` (the scenario specs, ``()`` for a function) and ``args.held_out`` (specs, seeds) or None."""
    defaults = {"frames": args.frames, "frame_step": args.frame_step, "repeats": args.repeats, "frame": args.frame}
    args.parts = scenarios.parse_specs(args.scenario, defaults) if path else ()
    args.held_out = None
    if args.holdout is None:
        return
    if not path:
        raise ValueError("--holdout needs --problem path")
    if args.groups != 8:
        raise ValueError(f"--holdout compares with {holdout.REFERENCE}, a table of 8 groups; --groups is {args.groups}")
    seeds = [item for item in args.holdout if item.startswith("seeds=")]
    try:
        seed_list = tuple(int(v) for item in seeds for v in item[len("seeds="):].split(","))
    except ValueError:
        raise ValueError(f"--holdout: expected seeds=S1,S2,... of integers, got {seeds}") from None
    specs = scenarios.parse_specs([item for item in args.holdout if item not in seeds], defaults)
    args.held_out = (specs or args.parts, seed_list or holdout.DEFAULT_SEEDS)


def _load_init(name: str, groups: int) -> np.ndarray:
    path = Path(name) if Path(name).suffix else hyperparams.shipped(name)
    return hyperparams.load(path, expect_groups=groups).table


def part_objective(args, spec: scenarios.ScenarioSpec, device: torch.device):
    """The objective of one scenario part, as the arguments describe it, on ``device``."""
    config = PlannerConfig(groups=args.groups, particles=args.particles, device=str(device))
    return scenarios.objective_for(spec, args.objective, config, device, iterations=args.iterations,
                                   aggregate=args.aggregate, iteration_weight=args.iteration_weight,
                                   no_path_penalty=args.no_path_penalty, compile=not args.no_compile)


def build_evaluator(args, device: torch.device, backend) -> Evaluator:
    """Every part's objective, on ``device``, scored in ``--chunks`` chunks on ``backend``."""
    if args.problem != "path":
        problem = problems.benchmark(args.problem, args.dims, device=device)
        objective = LFVObjective(problem, args.particles, args.iterations, args.repeats, not args.no_compile,
                                 args.aggregate)
        return Evaluator((objective,), (args.problem,), backend, args.chunks, device, progress=True)
    objectives = tuple(part_objective(args, spec, device) for spec in args.parts)
    return Evaluator(objectives, tuple(s.label for s in args.parts), backend, args.chunks, device, progress=True)


def run_settings(args) -> dict:
    """The settings that define a run (stored in checkpoints and the YAML metadata).

    For the path problem ``scenario`` lists each part's settings (the
    defaults ``--frames`` etc. are in them).
    """
    settings = {k: getattr(args, k) for k in RUN_KEYS}
    if args.problem != "path":
        settings.update(scenario=None, frames=None, frame_step=None, frame=None, iteration_weight=None,
                        no_path_penalty=None)
        return settings
    settings.update(scenario=[s.settings(args.objective) for s in args.parts], frames=None, frame_step=None,
                    frame=None, repeats=None, dims=None)
    if args.held_out:
        specs, seeds = args.held_out
        settings["holdout"] = {"scenarios": [s.settings(args.objective) for s in specs], "seeds": list(seeds)}
    if args.objective == "episode":
        settings.update(iterations=None, aggregate=None)
    else:
        settings.update(iteration_weight=None, no_path_penalty=None)
    return settings


def metadata(args, settings: dict, score: float, evolutions: int, best_seen: float) -> dict:
    """What the YAML file says about where its table came from."""
    return {
        "name": args.out.stem,
        "source": "sepso_planner evolve (HSEF: H-SEPSO over batched L-SEPSO)",
        **settings,
        "score": float(score),
        "best_score_seen": float(best_seen),
        "evolutions": int(evolutions),
        "package_version": sepso_planner.__version__,
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
    }


def score_held_out(args, table: np.ndarray, device: torch.device) -> dict:
    """``table`` ``(G, 6)`` and the paper's set on the held-out parts and seeds (:mod:`.holdout`)."""
    specs, seeds = args.held_out
    parts = [(s.label, part_objective(args, dataclasses.replace(s, repeats=1), device)) for s in specs]
    reference = hyperparams.load(hyperparams.shipped(holdout.REFERENCE), expect_groups=args.groups).table
    return holdout.report({"evolved": table, holdout.REFERENCE: reference}, parts, seeds, device)


def write_outputs(args, workflow: Workflow, settings: dict, chosen=None, held_out: dict | None = None) -> None:
    """YAML, CSV, PNG and checkpoint from the last whole evolution.

    The YAML holds ``chosen`` (table, score) from the final selection, else
    the best table seen, and the ``held_out`` report beside the settings'
    ``holdout``; nothing is written before a first whole evolution.
    """
    mon = workflow.monitor
    mon.load_state_dict(workflow.snapshot["monitor"])  # drop a half-recorded evolution
    if mon.best_table is not None:
        table, score = chosen or (mon.best_table, mon.best_score)
        meta = metadata(args, settings, score, len(mon.records), mon.best_score)
        if held_out:
            meta["holdout"] = {**settings["holdout"], "reference": holdout.REFERENCE, **held_out}
        hyperparams.save(HyperParams(np.round(table, 6), meta), args.out)
    mon.write_csv(args.log_dir / "history.csv")
    mon.plot(args.log_dir / "curve.png", f"H-SEPSO on {args.problem} ({args.objective})")
    save_checkpoint(args.log_dir / "checkpoint.pt", workflow, settings)


def build_workflow(args, settings: dict, device: torch.device, backend) -> Workflow:
    evaluator = build_evaluator(args, device, backend)
    upper = UpperSwarm(args.groups, args.candidates_per_group, args.evolutions,
                       generator(args.seed, 0, INIT_STREAM), start=args.init_table)
    workflow = Workflow(upper, evaluator, args.seed)
    if args.resume:
        saved = load_checkpoint(args.log_dir / "checkpoint.pt", settings, ignore=RESUME_MAY_CHANGE)
        workflow.load_state_dict(saved)
    return workflow


def evolve(args, workflow: Workflow, settings: dict) -> None:
    """Run the remaining evolutions with a progress bar, checkpointing as it goes."""
    with tqdm(total=args.evolutions, initial=workflow.evolution, desc="evolve", unit="evo", file=sys.stderr) as bar:
        while workflow.evolution < args.evolutions:
            rec = workflow.step()
            bar.update(1)
            bar.set_postfix(best=f"{rec.best_score:.4g}", evals_per_s=f"{rec.evaluations / max(rec.seconds, 1e-9):.3g}")
            if workflow.evolution % args.checkpoint_every == 0:
                save_checkpoint(args.log_dir / "checkpoint.pt", workflow, settings)


def main(argv=None) -> int:
    args = parse_args(argv)
    if args.threads:
        torch.set_num_threads(args.threads)
    try:
        backend = open_backend(args.backend, args.address, args.workers, args.threads or 1, args.max_retries)
    except (ConnectionError, RuntimeError) as exc:
        print(f"evolve: --backend {args.backend}: {exc}", file=sys.stderr)
        return 2
    with backend:
        return run_with(args, backend)


def run_with(args, backend) -> int:
    """The whole command on an open backend: evolve, select, score the held-out work, write; the exit code."""
    device = PlannerConfig(device=args.device).torch_device()
    settings = run_settings(args)
    try:
        workflow = build_workflow(args, settings, device, backend)
    except (ValueError, FileNotFoundError) as exc:
        print(f"evolve: {exc}", file=sys.stderr)
        return 2
    try:
        evolve(args, workflow, settings)
        chosen = workflow.select(args.final_repeats) if args.final_repeats else None
        table = chosen[0] if chosen else workflow.monitor.best_table
        held_out = score_held_out(args, table, device) if args.held_out else None
    except KeyboardInterrupt:
        write_outputs(args, workflow, settings)
        print(f"\nevolve: interrupted after {workflow.snapshot['upper']['evolution']} of {args.evolutions} evolutions; "
              f"saved what it had to {args.out} and {args.log_dir} (continue with --resume)", file=sys.stderr)
        return 130
    write_outputs(args, workflow, settings, chosen, held_out)
    score = chosen[1] if chosen else workflow.monitor.best_score
    print(f"evolve: score {score:.6g} after {workflow.evolution} evolutions "
          f"(best seen {workflow.monitor.best_score:.6g}); wrote {args.out}, {args.log_dir}/history.csv, curve.png, checkpoint.pt")
    if held_out:
        mean = held_out["mean_score"]
        print(f"evolve: held out ({len(held_out['results'])} scenarios x {len(args.held_out[1])} seeds): "
              f"score {mean['evolved']:.6g}, {holdout.REFERENCE} {mean[holdout.REFERENCE]:.6g}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
