"""How the planner node builds one engine from its parameter values, and applies new values to a built one.

A compiled engine comes from the engine store
(:mod:`sepso_planner.engine.engine_store`) when ``prebuilt_engines`` is on:

- stored already: loaded, in milliseconds;
- not stored, beside planning (a rebuild on the pool's worker thread): built
  in a child process, stored, then loaded, so the planning thread never
  shares the GIL with a compile;
- not stored, at start-up (nothing plans yet): compiled here, where a warm
  inductor cache makes it take seconds.

If the child fails, the engine is compiled here after all, and the reason is
logged: the node keeps working, with the old pauses.
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np

from sepso_planner.engine.engine_store import EngineStore, EngineStoreError
from sepso_planner.engine.grid_map import GridMap
from sepso_planner.engine.hyperparams import HyperParams
from sepso_planner.engine.planner import EngineFunctions, Planner
from sepso_planner.engine.config import PlannerConfig
from sepso_planner.engine.scene import Scene

from . import planner_params as pp

Log = Callable[[str], None]


def build_engine(values: dict, capacity: int, beside_planning: bool = False, log: Log | None = None) -> Planner:
    """An engine for parameter values ``values`` and ``capacity`` edges, ready to plan; see the module docstring.

    It is warmed up (one plan on :func:`warmup_scene`) unless it comes from the
    store beside planning. A stored engine's functions ran when they were built,
    and loading compiles nothing, so the warm-up would only hold the GIL against
    the planning thread: one compiled call at 1024 edges holds it about 26 ms,
    more than a 30 Hz frame's idle time. Measured (paper model, 180 particles,
    2-core CPU, a storm beside it): a loaded engine's first plan took 19.7 /
    21.6 / 61.8 ms at 32 / 256 / 1024 edges against 12-13 / 16-21 / 52-57 ms
    for the plans after it.
    """
    config, hyper = pp.engine_config(values, capacity), pp.load_hyper(values)
    scene = warmup_scene(values)
    functions = prebuilt_functions(values, config, hyper, scene, beside_planning, log)
    planner = Planner(config, hyper, functions=functions)
    if functions is None or not beside_planning:
        planner.warmup(scene)
    return planner


def prebuilt_functions(values: dict, config: PlannerConfig, hyper: HyperParams, scene: Scene, beside_planning: bool,
                       log: Log | None = None) -> EngineFunctions | None:
    """The engine's functions from the store (built in a child if due), or None: compile them here."""
    if not (config.compile and values["prebuilt_engines"]):
        return None
    store = EngineStore(values["engine_store_dir"] or None)
    functions = store.load(config, scene)
    if functions is None and not beside_planning and log is not None:
        log(f"no stored engine for {config.edge_capacity} edges: compiling it in this process "
            f"(`prebuild` with the same parameters stores it ahead)")
    if functions is not None or not beside_planning:
        return functions
    try:
        return store.build(config, hyper, scene)
    except EngineStoreError as exc:
        if log is not None:
            log(f"prebuilding the engine for {config.edge_capacity} edges failed, compiling it in this process: {exc}")
        return None


def warmup_scene(values: dict) -> Scene:
    """The scene an engine is warmed up on: no obstacles, the node's bounds and radius (compiled in), a free map if used."""
    bounds = pp.bounds(values)
    grid = free_grid(bounds) if values["use_map"] else None  # compiles the map's check at its capacity
    return Scene((), bounds, values["robot_radius"], grid=grid)


def free_grid(bounds, cells: int = 16) -> GridMap:
    """A free map covering ``bounds``, ``cells`` along its longer side: enough for a warm-up plan inside its rim."""
    res = max(bounds.xmax - bounds.xmin, bounds.ymax - bounds.ymin) / cells
    w, h = (math.ceil((hi - lo) / res - 1e-9) for lo, hi in ((bounds.xmin, bounds.xmax), (bounds.ymin, bounds.ymax)))
    return GridMap.from_values(np.zeros(w * h, dtype=np.int8), w, h, res, (bounds.xmin, bounds.ymin, 0.0))


def apply_values(engine: Planner, values: dict) -> None:
    """Parameter values onto a built engine, as far as it can take them without a rebuild."""
    config = pp.applied_config(engine.config, values)
    if config.seed != engine.config.seed:
        engine.reset(config.seed)
    if config.groups == values["groups"]:  # a table for another group count waits for its engines
        engine.hyper = pp.load_hyper(values)
    engine.config = config
