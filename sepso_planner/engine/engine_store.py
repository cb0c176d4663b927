"""Engines compiled ahead of time in another process, kept on disk by what they were compiled for.

A compiled engine (:class:`~sepso_planner.engine.planner.EngineFunctions`)
depends only on a few of the planner's settings: the swarm and path sizes, the
edge and map-cell capacities, the polish's shape, prediction (and its turns) on or off, the
robot radius, the device and torch's thread count.  The store keys an entry by
those, the torch and Python versions, the CPU (inductor's code is for its flags), a digest of this package's engine
sources and whether the native contact kernel is in use (a step compiled
with it calls it), so any change to what was compiled is a new entry; AT, PI, penalty
and prediction numbers are tensors or host-side settings and share an entry.

- :meth:`EngineStore.load` gives the entry's functions, or None if there is none;
- :meth:`EngineStore.build` makes the entry in a child process
  (:mod:`sepso_planner.engine.aot_build`) and loads it: the calling thread
  only waits, without the GIL, so a planner in the same process keeps planning.

A loaded function checks its inputs against what it was compiled for; inputs
it refuses (which a complete key never lets happen) are run by a compile in
this process instead, with a warning, so a plan is never wrong, only slow.
Entries are written to a temporary folder and renamed into place, so two
processes building the same entry never see half of one; past
:data:`MAX_ENTRIES` the least recently used are removed (:mod:`.disk_cache`).
"""

from __future__ import annotations

import hashlib
import json
import os
import pickle
import subprocess
import sys
import time
import warnings
from dataclasses import dataclass
from pathlib import Path

import torch

from . import disk_cache, exported
from .aot_build import BuildRequest, niced, package_path
from .config import COMPILED_FIELDS, PlannerConfig
from .hyperparams import HyperParams
from .planner import EAGER, EngineFunctions, compiled_fields
from .scene import Scene

MAX_ENTRIES = 32  # about 6 MB each (the polish is most of it)
BUILD_TIMEOUT_S = 3600.0  # a cold build of the node's default engine takes about 3 min on a 2-core CPU


class EngineStoreError(RuntimeError):
    """A build in the child process failed; the message ends with what it printed last."""


def default_root() -> Path:
    """``$XDG_CACHE_HOME/sepso_planner/engines`` (``~/.cache`` without it)."""
    return disk_cache.cache_root("engines")


def compiled_config(config: PlannerConfig) -> PlannerConfig:
    """``config`` with what the compiled functions do not depend on at its defaults.

    The builder plans its warm-up with this, so it runs every iteration and the
    polish (no time limits, polish on) whatever the node's settings are.
    """
    kept = {name: getattr(config, name) for name in COMPILED_FIELDS}
    on = lambda flag: 1.0 if flag else 0.0  # noqa: E731
    return PlannerConfig(**kept, device=str(config.torch_device()), prediction_horizon_s=on(config.predicts),
                         prediction_turn_speed=on(config.turns), prediction_replan_s=on(config.turns))


@dataclass(frozen=True)
class StoreKey:
    """What an entry was compiled for; ``name`` is its folder."""

    fields: tuple  # ((name, value), ...) sorted

    @classmethod
    def of(cls, config: PlannerConfig, scene: Scene, threads: int) -> "StoreKey":
        fields = dict(compiled_config(config).as_dict(), robot_radius=scene.robot_radius, map=scene.grid is not None,
                      threads=threads, **exported.toolchain())
        return cls(tuple(sorted(fields.items())))

    @property
    def name(self) -> str:
        return hashlib.sha256(json.dumps(self.fields).encode()).hexdigest()[:24]


class Checked:
    """A loaded function; inputs it was not compiled for go to a compile of ``original`` in this process."""

    def __init__(self, loaded, original, name: str):
        self.loaded, self.original, self.name = loaded, original, name
        self.fallback = None

    def __call__(self, *args, **kwargs):
        try:
            return self.loaded(*args, **kwargs)
        except RuntimeError as exc:
            if not str(exc).startswith(exported.REFUSED):
                raise
            reason = str(exc)
        if self.fallback is None:
            warnings.warn(f"the prebuilt {self.name} refused its inputs, compiling it here: {reason[:300]}",
                          RuntimeWarning, stacklevel=2)
            self.fallback = exported.ExportOnFirstCall(self.original)
        return self.fallback(*args, **kwargs)


_LOADED: dict[Path, EngineFunctions] = {}  # entry folder -> its functions, loaded once per process


class EngineStore:
    """Engines compiled ahead of time under ``root`` (default :func:`default_root`); see the module docstring.

    An entry is loaded once per process and its functions shared by every
    engine built from it (they hold no state of a plan): each load keeps its
    kernels in memory for the life of the process, so loading again on every
    rebuild would grow the node by megabytes a build.
    """

    def __init__(self, root: Path | str | None = None, timeout_s: float = BUILD_TIMEOUT_S):
        self.root = Path(root) if root else default_root()
        self.timeout_s = timeout_s

    def has(self, config: PlannerConfig, scene: Scene) -> bool:
        """Whether the entry for ``config`` and ``scene`` is stored (nothing is loaded to say so)."""
        return self._complete(self._folder(config, scene), compiled_fields(config.torch_device()))

    def load(self, config: PlannerConfig, scene: Scene) -> EngineFunctions | None:
        """The stored functions for an engine of ``config`` warmed up on ``scene``, or None if none are stored."""
        folder = self._folder(config, scene)
        if folder in _LOADED:
            return _LOADED[folder]
        names = compiled_fields(config.torch_device())
        if not self._complete(folder, names):
            return None
        disk_cache.touch(folder)
        loaded = []
        for name, original in zip(EngineFunctions._fields, EAGER):
            if name not in names:  # runs uncompiled (see compiled_fields)
                loaded.append(original)
                continue
            loaded.append(Checked(exported.load(package_path(folder, name)), original, name))
        _LOADED[folder] = EngineFunctions(*loaded)
        return _LOADED[folder]

    def build(self, config: PlannerConfig, hyper: HyperParams, scene: Scene) -> EngineFunctions:
        """Compile the entry for ``config`` and ``scene`` in a child process, store it, and load it."""
        threads = torch.get_num_threads()
        key = StoreKey.of(config, scene, threads)
        with disk_cache.writing(self.root, key.name) as out:
            request = out.parent / "request.pkl"
            request.write_bytes(pickle.dumps(BuildRequest(compiled_config(config), hyper, scene, threads)))
            self._run_builder(request, out)
            (out / "key.json").write_text(json.dumps(dict(key.fields), indent=1))
        disk_cache.prune(self.root, MAX_ENTRIES)
        functions = self.load(config, scene)
        if functions is None:
            raise EngineStoreError(f"the entry {key.name} was built but cannot be found under {self.root}")
        return functions

    def _folder(self, config: PlannerConfig, scene: Scene) -> Path:
        return self.root / StoreKey.of(config, scene, torch.get_num_threads()).name

    @staticmethod
    def _complete(folder: Path, names: tuple[str, ...]) -> bool:
        """Whether ``folder`` holds the compiled function of every one of ``names``."""
        return all(Path(f"{package_path(folder, name)}.sig").is_file() for name in names)

    def _run_builder(self, request: Path, out: Path) -> None:
        cmd = niced([sys.executable, "-m", "sepso_planner.engine.aot_build", str(request), str(out), str(os.getpid())])
        t0 = time.perf_counter()
        try:
            done = subprocess.run(cmd, capture_output=True, text=True, timeout=self.timeout_s, check=False)
        except subprocess.TimeoutExpired as exc:
            raise EngineStoreError(f"building an engine took more than {self.timeout_s:.0f} s") from exc
        if done.returncode != 0:
            tail = (done.stderr or done.stdout).strip().splitlines()[-3:]
            raise EngineStoreError(f"the engine builder exited with {done.returncode} after "
                                   f"{time.perf_counter() - t0:.1f} s: {' | '.join(tail)}")
