"""``evolve``: evolve a hyper-parameter table offline and write it as a planner YAML file.

    ros2 run sepso_planner evolve --problem path --scenario paper --evolutions 40 \\
        --candidates-per-group 2 --out config/hyperparams/my_path.yaml

Point the planner's ``hyperparams_file`` at the result.  Beside it, under
``--log-dir`` (default ``log/evolve/<name>``), go ``history.csv`` (the best
score per evolution), ``curve.png`` (the paper's Fig. SE_curves) and
``checkpoint.pt`` (every ``--checkpoint-every`` evolutions and on exit);
``--resume`` continues from the checkpoint, Ctrl-C saves what the run has and
exits with 130.  ROS arguments (``--ros-args ... [--]``) are ignored.
"""

from __future__ import annotations

import argparse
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

from . import problems
from .objectives import EpisodeObjective, LFVObjective
from .upper import UpperSwarm
from .workflow import INIT_STREAM, Workflow, generator, load_checkpoint, save_checkpoint

PROBLEMS = ("path", *problems.FUNCTIONS)
# The settings that define a run: stored in checkpoints and YAML metadata; a resumed
# run must share them all but evolutions and final_repeats.
RUN_KEYS = (
    "problem", "objective", "scenario", "frames", "frame_step", "frame", "candidates_per_group", "repeats",
    "aggregate", "iterations", "final_repeats", "groups", "particles", "dims", "seed", "init",
    "iteration_weight", "no_path_penalty", "evolutions",
)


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
    a("--scenario", default="paper", help="scenario name or YAML path for --problem path (default paper)")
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
    a("--threads", type=int, default=0, help="torch CPU threads (default: torch's choice)")
    a("--no-compile", action="store_true", help="run the lower swarms eagerly (no torch.compile)")
    return p


def parse_args(argv=None) -> argparse.Namespace:
    p = build_parser()
    args = p.parse_args(strip_ros_args(list(sys.argv[1:] if argv is None else argv)))
    path = args.problem == "path"
    args.objective = args.objective or ("episode" if path else "lfv")
    if args.objective == "episode" and not path:
        p.error("--objective episode needs --problem path")
    if args.seed < 0 or args.threads < 0 or args.final_repeats < 0:
        p.error("--seed, --threads and --final-repeats must be >= 0")
    if args.frame < 0:
        p.error("--frame must be >= 0")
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


def _load_init(name: str, groups: int) -> np.ndarray:
    path = Path(name) if Path(name).suffix else hyperparams.shipped(name)
    return hyperparams.load(path, expect_groups=groups).table


def build_objective(args, device: torch.device):
    """The objective the arguments describe, on ``device``."""
    compile = not args.no_compile
    if args.problem != "path":
        problem = problems.benchmark(args.problem, args.dims, device=device)
        return LFVObjective(problem, args.particles, args.iterations, args.repeats, compile, args.aggregate)
    config = PlannerConfig(groups=args.groups, particles=args.particles, device=str(device))
    if args.objective == "lfv":
        frame = problems.scenario_frames(args.scenario, args.frame + 1, config, device)[args.frame]
        return LFVObjective(frame, args.particles, args.iterations, args.repeats, compile, args.aggregate)
    frames = tuple(problems.scenario_frames(args.scenario, args.frames, config, device, step=args.frame_step))
    return EpisodeObjective(frames, config, args.repeats, args.iteration_weight, args.no_path_penalty, compile)


def run_settings(args) -> dict:
    """The settings that define a run (stored in checkpoints and the YAML metadata)."""
    settings = {k: getattr(args, k) for k in RUN_KEYS}
    if args.problem != "path":
        settings.update(scenario=None, frames=None, frame_step=None, frame=None, iteration_weight=None,
                        no_path_penalty=None)
    elif args.objective == "episode":
        settings.update(dims=None, frame=None, iterations=None, aggregate=None)
    else:
        settings.update(dims=None, frames=None, frame_step=None, iteration_weight=None, no_path_penalty=None)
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


def write_outputs(args, workflow: Workflow, settings: dict, chosen=None) -> None:
    """YAML, CSV, PNG and checkpoint from the last whole evolution.

    The YAML holds ``chosen`` (table, score) from the final selection, else
    the best table seen; nothing is written before a first whole evolution.
    """
    mon = workflow.monitor
    mon.load_state_dict(workflow.snapshot["monitor"])  # drop a half-recorded evolution
    if mon.best_table is not None:
        table, score = chosen or (mon.best_table, mon.best_score)
        meta = metadata(args, settings, score, len(mon.records), mon.best_score)
        hyperparams.save(HyperParams(np.round(table, 6), meta), args.out)
    mon.write_csv(args.log_dir / "history.csv")
    mon.plot(args.log_dir / "curve.png", f"H-SEPSO on {args.problem} ({args.objective})")
    save_checkpoint(args.log_dir / "checkpoint.pt", workflow, settings)


def build_workflow(args, settings: dict, device: torch.device) -> Workflow:
    objective = build_objective(args, device)
    upper = UpperSwarm(args.groups, args.candidates_per_group, args.evolutions,
                       generator(args.seed, 0, INIT_STREAM), start=args.init_table)
    workflow = Workflow(upper, objective, args.seed, device)
    if args.resume:
        saved = load_checkpoint(args.log_dir / "checkpoint.pt", settings, ignore=("evolutions", "final_repeats"))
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
    device = PlannerConfig(device=args.device).torch_device()
    settings = run_settings(args)
    try:
        workflow = build_workflow(args, settings, device)
    except ValueError as exc:
        print(f"evolve: {exc}", file=sys.stderr)
        return 2
    try:
        evolve(args, workflow, settings)
        chosen = workflow.select(args.final_repeats) if args.final_repeats else None
    except KeyboardInterrupt:
        write_outputs(args, workflow, settings)
        print(f"\nevolve: interrupted after {workflow.snapshot['upper']['evolution']} of {args.evolutions} evolutions; "
              f"saved what it had to {args.out} and {args.log_dir} (continue with --resume)", file=sys.stderr)
        return 130
    write_outputs(args, workflow, settings, chosen)
    score = chosen[1] if chosen else workflow.monitor.best_score
    print(f"evolve: score {score:.6g} after {workflow.evolution} evolutions "
          f"(best seen {workflow.monitor.best_score:.6g}); wrote {args.out}, {args.log_dir}/history.csv, curve.png, checkpoint.pt")
    return 0


if __name__ == "__main__":
    sys.exit(main())
