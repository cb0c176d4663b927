"""The planner node's parameters and how they map onto the engine (no rclpy here beyond the spec table).

Values are validated as a whole, so the parameter callback can refuse a bad
change with the engine's own reason, and the node can tell whether a change
needs a new engine (shapes, device, compiled constants) or just a new config.
"""

from __future__ import annotations

import functools
import math
from pathlib import Path

from sepso_planner.engine import hyperparams
from sepso_planner.engine.config import COMPILED_FIELDS, ROBOT_RADIUS_M, PlannerConfig, prediction_switches
from sepso_planner.engine.hyperparams import HyperParams
from sepso_planner.engine.scene import Bounds

from .parameters import ParamSpec, check_frame_id

DEFAULT_HYPERPARAMS = "paper_sepso_path"
MIN_PATH_RESOLUTION_M = 0.001  # a millimetre: finer is no use to a controller
MIN_PLAN_RATE_HZ = 0.01  # a timer period must fit rclpy's nanosecond integer; one plan per 100 s is slow enough

PARAMS = (
    ParamSpec("groups", 8, "G: swarm groups, one hyper-parameter row each", (1, 256)),
    ParamSpec("particles", 170, "N: particles per group", (1, 100000)),
    ParamSpec("waypoints", 8, "W: free waypoints between start and goal", (1, 256)),
    ParamSpec("max_iterations", 0, "Iteration budget per plan (0: 50 with AT, 30 without)", (0, 100000)),
    ParamSpec("gamma", 0.25, "PI: fraction of each group seeded around the previous path", (0.0, 1.0)),
    ParamSpec("pi_interval", 0.5, "PI: seed half-width as a fraction of range / (W + 1)", (0.0, 10.0)),
    ParamSpec("truncation_window", 20, "AT: TW, iterations over which the best fitness must settle", (1, 10000)),
    ParamSpec("delta", 0.10, "AT: std of the best fitness (m) below which a plan stops", (0.0, 1000.0)),
    ParamSpec("min_iterations", 5, "AT never stops a plan before this many iterations", (1, 100000)),
    ParamSpec("time_budget_s", 0.015, "Deadline of a plan, seconds: with a collision-free path known, stop before another iteration and the polish would overrun it (0: off)", (0.0, 3600.0)),
    ParamSpec("max_plan_time_s", 0.1, "Without a collision-free path after this long a plan gives up and answers NO_COLLISION_FREE_PATH, so a hard frame cannot stall the node (0: off)", (0.0, 3600.0)),
    ParamSpec("alpha", 0.30, "Penalty weight of a crossing, metres (fitness = length + alpha·Q^beta)", (0.0, 1e6)),
    ParamSpec("beta", 4.0, "Penalty exponent", (0.0, 16.0)),
    ParamSpec("robot_radius", ROBOT_RADIUS_M, "Clearance: obstacles are inflated by this radius, metres (0.08: a 5 cm robot with a 3 cm margin)", (0.0, 100.0)),
    ParamSpec("use_pi", True, "Priori initialisation from the previous frame's path"),
    ParamSpec("use_at", True, "Auto truncation"),
    ParamSpec("shortcut", True, "Polish the answer (shortcut, then corner tightening); off: the paper's raw output"),
    ParamSpec("refine_rounds", 4, "Corner-tightening sweeps of the polish (0: shortcut only)", (0, 64)),
    ParamSpec("polish_group_bests", True, "Also polish each group's best path and publish the shortest free one"),
    ParamSpec("prediction_horizon_s", 4.0, "Moving-obstacle prediction horizon, seconds (0: off)", (0.0, 600.0)),
    ParamSpec("prediction_weight", 0.30, "Weight of the prediction penalty, metres (+ weight·Q_p^beta)", (0.0, 1e6)),
    ParamSpec("robot_speed", 0.3, "Robot speed along the plan, m/s: when it meets the moving obstacles", (0.001, 100.0)),
    ParamSpec("prediction_spread", 0.05, "Growth of the predicted clearance, m/s, for obstacles that may turn", (0.0, 100.0)),
    ParamSpec("prediction_near_s", 1.5, "A predicted contact within this many seconds counts twice in Q_p (0: off)",
              (0.0, 600.0)),
    ParamSpec("prediction_turn_speed", 0.1, "Movers may turn at once at up to this speed, m/s: the drive until the "
              "next plan keeps clear of wherever they could be by then (0: off)", (0.0, 100.0)),
    ParamSpec("prediction_replan_s", 0.1, "Seconds until the next plan sees a turn: the replanning period (0: off)",
              (0.0, 60.0)),
    ParamSpec("device", "auto", "Torch device: auto (CUDA when present), cpu, cuda or cuda:N"),
    ParamSpec("seed", 0, "Seed of the swarm's random numbers", (0, 2**31 - 1)),
    ParamSpec("torch_threads", 1, "CPU threads for torch (0: torch's default); 1 holds up best when cores are shared", (0, 256)),
    ParamSpec("compile", True, "Compile the iteration and the polish into AOTInductor packages (warm-up at start, then fast)"),
    ParamSpec("prebuilt_engines", True, "Engines needed while planning are compiled in a child process and stored under engine_store_dir, and stored ones are loaded at start-up (false: compile in the node's process, which slows and silences its planning for up to a few hundred ms at a time)"),
    ParamSpec("engine_store_dir", "", "Where prebuilt engines are kept (empty: $XDG_CACHE_HOME/sepso_planner/engines, else ~/.cache/sepso_planner/engines)"),
    ParamSpec("edge_capacities", [32, 256, 1024], "Edge capacities compiled at start-up, smallest first (the node is ready once it is); others are built on a worker thread when a scene needs them"),
    ParamSpec("max_edges", 1024, "A scene with more obstacle edges is refused (TOO_MANY_EDGES): what one frame may cost", (1, 1 << 20)),
    ParamSpec("hyperparams_file", "", f"Hyper-parameter YAML: a path or a shipped set name (empty: {DEFAULT_HYPERPARAMS})"),
    ParamSpec("bounds", [0.05, 0.05, 3.60, 3.60], "Planning area [xmin, ymin, xmax, ymax] in frame_id, metres (with use_map: the map's area)"),
    ParamSpec("use_map", False, "Plan on the OccupancyGrid from 'map' as the static part of every scene; until one is taken in, frames get NO_MAP"),
    ParamSpec("map_cell_capacity", 1 << 21, "Cells of the largest map the engines take (compiled; a larger map is refused as BAD_MAP)", (1024, 1 << 24)),
    ParamSpec("map_samples", 16, "Clearance samples per path segment on the map (compiled)", (2, 256)),
    ParamSpec("map_occupied_threshold", 65, "Map cells with at least this occupancy (0-100) are obstacles", (1, 100)),
    ParamSpec("map_unknown_is_occupied", True, "Unknown map cells (-1) are obstacles"),
    ParamSpec("frame_id", "map", "Frame the obstacles, start and goal must be in; the plan is published in it"),
    ParamSpec("plan_rate_hz", 0.0, "0: plan on every new obstacle frame; > 0: plan on a timer at this rate", (0.0, 1000.0)),
    ParamSpec("sync_timeout_s", 0.05, "How long a frame waits for its start and goal (same stamp) before planning anyway", (0.0, 10.0)),
    ParamSpec("path_resolution", 0.0, "Poses of the published path at most this far apart, metres (0: the waypoints only)", (0.0, 100.0)),
    ParamSpec("use_final_approach_orientation", False, "The path's last pose faces along its last segment instead of the goal's heading (as Nav2's planners)"),
    ParamSpec("publish_markers", True, "Publish plan_markers for RViz"),
    ParamSpec("autostart", True, "Configure and activate at start-up (false: wait for a lifecycle manager)", read_only=True),
    ParamSpec("diagnostics_period_s", 1.0, "Period of /diagnostics", (0.05, 60.0)),
)

# Engine settings compiled into its step (tensor shapes, device, loop counts): a change needs new engines.
# So do the robot radius (a compiled constant: as a tensor it slowed the contact kernel 2.2x) and
# switching prediction, or its turns, on or off; every other parameter applies to the engines in use.
COMPILED = ("groups", "particles", "waypoints", "device", "compile", "refine_rounds", "polish_group_bests")
REBUILD = set(COMPILED) | {"edge_capacities", "robot_radius", "use_map", "map_cell_capacity", "map_samples"}
MAP_INTAKE = {"frame_id", "map_occupied_threshold", "map_unknown_is_occupied", "use_map"}  # the map is read again
MAX_CAPACITY = 1 << 20


def defaults() -> dict:
    """Every parameter's default value by name: what a node with no overrides runs with."""
    return {p.name: p.default for p in PARAMS}


def needs_rebuild(before: dict, after: dict) -> bool:
    """Whether going from parameter values ``before`` to ``after`` needs newly built engines."""
    return any(before[n] != after[n] for n in REBUILD) or switches(before) != switches(after)


def switches(values: dict) -> tuple[bool, bool]:
    """:func:`~sepso_planner.engine.config.prediction_switches` of parameter values."""
    return prediction_switches(values["prediction_horizon_s"], values["prediction_turn_speed"],
                               values["prediction_replan_s"])


def ladder(values: dict) -> list[int]:
    """The edge capacities to compile at start-up, ascending and unique."""
    return sorted(set(int(c) for c in values["edge_capacities"]))


def applied_config(engine: PlannerConfig, values: dict) -> PlannerConfig:
    """``values`` as a config for an engine already built as ``engine``: its compiled settings stay."""
    keep = {name: getattr(engine, name) for name in (*COMPILED_FIELDS, "device", "compile")}
    predicts, turns = switches(values)
    if engine.predicts != predicts:  # on/off changes the compiled step
        keep["prediction_horizon_s"] = engine.prediction_horizon_s
    if engine.turns != turns:
        keep.update(prediction_turn_speed=engine.prediction_turn_speed, prediction_replan_s=engine.prediction_replan_s)
    return engine_config(values, engine.edge_capacity).with_changes(**keep)


def engine_config(values: dict, capacity: int | None = None) -> PlannerConfig:
    """The engine configuration the parameter values describe; ``ValueError`` says what is wrong."""
    return PlannerConfig(
        groups=values["groups"], particles=values["particles"], waypoints=values["waypoints"],
        max_iterations=values["max_iterations"] or None, gamma=values["gamma"], pi_interval=values["pi_interval"],
        truncation_window=values["truncation_window"], delta=values["delta"], min_iterations=values["min_iterations"],
        time_budget_s=values["time_budget_s"], max_plan_time_s=values["max_plan_time_s"],
        alpha=values["alpha"], beta=values["beta"], use_pi=values["use_pi"], use_at=values["use_at"],
        shortcut=values["shortcut"], refine_rounds=values["refine_rounds"],
        polish_group_bests=values["polish_group_bests"], device=values["device"], seed=values["seed"], compile=values["compile"],
        edge_capacity=capacity, prediction_horizon_s=values["prediction_horizon_s"],
        prediction_weight=values["prediction_weight"], robot_speed=values["robot_speed"],
        prediction_spread=values["prediction_spread"], prediction_near_s=values["prediction_near_s"],
        prediction_turn_speed=values["prediction_turn_speed"], prediction_replan_s=values["prediction_replan_s"],
        grid_samples=values["map_samples"],
        grid_capacity=values["map_cell_capacity"] if values["use_map"] else None,
    )


def hyperparams_path(value: str) -> Path:
    """Resolve ``hyperparams_file``: empty for the default, a shipped set name, or a file path."""
    if not value:
        return hyperparams.shipped(DEFAULT_HYPERPARAMS)
    path = Path(value).expanduser()
    if path.suffix in (".yaml", ".yml") or path.exists():
        return path
    return hyperparams.shipped(value)


def load_hyper(values: dict) -> HyperParams:
    """The hyper-parameter set for ``values``, checked against its group count.

    Read once per file version: every parameter change is validated with it,
    and a storm of changes must not read and parse the YAML each time.
    """
    try:
        path = hyperparams_path(values["hyperparams_file"])
        return _load_hyper(str(path), path.stat().st_mtime_ns, values["groups"])
    except FileNotFoundError as exc:
        raise ValueError(str(exc)) from exc


@functools.lru_cache(maxsize=32)
def _load_hyper(path: str, mtime_ns: int, groups: int) -> HyperParams:
    return hyperparams.load(path, expect_groups=groups)


def bounds(values: dict) -> Bounds:
    """The planning area; ``ValueError`` unless it is four finite numbers with min < max."""
    b = list(values["bounds"])
    if len(b) != 4 or not all(isinstance(v, (int, float)) and math.isfinite(v) for v in b):
        raise ValueError(f"bounds must be four finite numbers [xmin, ymin, xmax, ymax], got {b}")
    return Bounds(*map(float, b))


def validate(values: dict) -> None:
    """Raise ``ValueError`` with a reason if ``values`` cannot configure a planner."""
    engine_config(values)
    capacities = list(values["edge_capacities"])
    if not capacities or not all(isinstance(c, int) and 1 <= c <= MAX_CAPACITY for c in capacities):
        raise ValueError(f"edge_capacities must be one or more integers in [1, {MAX_CAPACITY}], got {capacities}")
    load_hyper(values)
    bounds(values)
    check_frame_id(values["frame_id"])
    if 0.0 < values["path_resolution"] < MIN_PATH_RESOLUTION_M:
        raise ValueError(f"path_resolution must be 0 (the waypoints) or at least {MIN_PATH_RESOLUTION_M} m, "
                         f"got {values['path_resolution']}")
    if 0.0 < values["plan_rate_hz"] < MIN_PLAN_RATE_HZ:
        raise ValueError(f"plan_rate_hz must be 0 (a plan per frame) or at least {MIN_PLAN_RATE_HZ}, got {values['plan_rate_hz']}")
