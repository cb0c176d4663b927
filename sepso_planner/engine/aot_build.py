"""Compile one engine's functions ahead of time, in a process of its own, and save them to files.

A compile inside the planner node's process shares the GIL with the planning
thread, and torch.compile holds it for stretches of up to a few hundred ms, so
a rebuild beside planning left the node silent for that long.  This process
plans the engine's warm-up with each of its compiled functions
(:class:`~sepso_planner.engine.planner.EngineFunctions`) compiled at its
first call for exactly those inputs into an AOTInductor package
(:mod:`~sepso_planner.engine.exported`); a second kind of call fails the
build instead of passing unnoticed.  The saved functions load in the node in milliseconds
(:mod:`sepso_planner.engine.engine_store`).

Run as ``python -m sepso_planner.engine.aot_build REQUEST OUT_DIR PARENT_PID``,
with REQUEST a pickled :class:`BuildRequest`.  It runs at a lower priority
(:data:`NICENESS`), so a planner on the same cores keeps its turn, and ends
when its parent does.  :func:`niced` starts it at that priority: set from
inside, it would come only after importing torch, some 3 s of CPU at the
planner's own priority.
"""

from __future__ import annotations

import ctypes
import json
import os
import pickle
import shutil
import signal
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import torch

from .config import PlannerConfig
from .exported import ExportOnFirstCall
from .hyperparams import HyperParams
from .planner import EAGER, EngineFunctions, Planner, compiled_fields
from .scene import Scene

NICENESS = 10  # CPU weight about a tenth of a planning thread's on a shared core (Linux CFS)
PR_SET_PDEATHSIG = 1  # linux/prctl.h


@dataclass(frozen=True)
class BuildRequest:
    """What the builder needs: the engine's configuration, a hyper-parameter set, the warm-up scene, torch's threads."""

    config: PlannerConfig
    hyper: HyperParams
    scene: Scene
    threads: int  # inductor's CPU code depends on the thread count it will run with


def package_path(folder: Path, name: str) -> Path:
    """Where an entry's function ``name`` is saved (its signature beside it)."""
    return folder / f"{name}.pt2"


def build(request: BuildRequest, out_dir: Path) -> dict[str, float]:
    """Compile the engine ``request`` describes into ``out_dir`` (one package per function); seconds in all.

    The packages come from, and go to, the in-process engines' package cache
    (:class:`~sepso_planner.engine.exported.ExportOnFirstCall`): an engine
    compiled in a process before, with this code, is copied, not compiled.
    """
    t0 = time.perf_counter()
    torch.set_num_threads(request.threads)
    names = compiled_fields(request.config.torch_device())
    recorders = EngineFunctions(*(ExportOnFirstCall(fn) if name in names else fn
                                  for name, fn in zip(EngineFunctions._fields, EAGER)))
    planner = Planner(request.config.with_changes(compile=False), request.hyper, functions=recorders)
    planner.warmup(request.scene)
    for name in names:
        recorder = getattr(recorders, name)
        if len(recorder.variants) != 1:
            raise RuntimeError(f"the warm-up called {name} with {len(recorder.variants)} kinds of input, not one")
        if not recorder.stored:
            raise RuntimeError(f"the package of {name} could not be kept under {recorder.root}")
        for suffix in ("", ".sig"):
            shutil.copyfile(f"{recorder.stored[0]}{suffix}", f"{package_path(out_dir, name)}{suffix}")
    return {"all": round(time.perf_counter() - t0, 3)}


def die_with_parent(parent: int) -> None:
    """End this build if the process that asked for it ends (Linux): nobody would load what it makes."""
    if sys.platform.startswith("linux"):
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)
    if os.getppid() != parent:  # it ended before the line above
        raise SystemExit("the process that asked for this engine has ended")


def niced(cmd: list[str]) -> list[str]:
    """``cmd`` run :data:`NICENESS` steps below this process's priority from its first instruction (``nice``, where there is one)."""
    tool = shutil.which("nice")
    return [tool, "-n", str(NICENESS), *cmd] if tool else cmd


def lower_priority() -> None:
    """At least :data:`NICENESS` (a build started without :func:`niced` lowers itself here)."""
    os.nice(max(0, NICENESS - os.nice(0)))


def main(argv: list[str] | None = None) -> int:
    request_path, out_dir, parent = (argv if argv is not None else sys.argv[1:])
    die_with_parent(int(parent))
    lower_priority()
    with open(request_path, "rb") as fh:
        request = pickle.load(fh)
    seconds = build(request, Path(out_dir))
    print(json.dumps({"compile_s": seconds}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
