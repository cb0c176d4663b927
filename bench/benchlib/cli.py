"""Command-line pieces every benchmark shares: device, threads, compile switch and JSON output."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import torch


def add_run_args(p: argparse.ArgumentParser, compile_switch: bool = True, json_help: str = "also write the rows as JSON") -> None:
    """``--device``, ``--threads``, ``--no-compile`` (unless ``compile_switch`` is off) and ``--json``."""
    p.add_argument("--device", default="auto", help="cpu, cuda or auto (default auto)")
    p.add_argument("--threads", type=int, default=0, help="torch threads (default: torch's choice)")
    if compile_switch:
        p.add_argument("--no-compile", action="store_true", help="run eagerly (no torch.compile)")
    p.add_argument("--json", metavar="PATH", help=json_help)


def checked_device(p: argparse.ArgumentParser, name: str) -> None:
    """Stop with the parser's error unless ``name`` is a device the engine accepts."""
    from sepso_planner.engine.config import PlannerConfig

    try:
        PlannerConfig(device=name)
    except ValueError as exc:
        p.error(str(exc))


def apply_threads(args: argparse.Namespace) -> None:
    """Pin torch's CPU threads when ``--threads`` asked for a count."""
    if args.threads:
        torch.set_num_threads(args.threads)


def write_json(data, path: str | None) -> None:
    """Write ``data`` as indented JSON to ``path``, if one was given."""
    if path:
        Path(path).write_text(json.dumps(data, indent=2))
