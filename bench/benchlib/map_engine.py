"""The planner node's engine for a map, as the map benchmarks run it: node defaults, ``use_map``, 16 waypoints."""

from __future__ import annotations

from sepso_planner.engine.config import MAP_WAYPOINTS  # chosen on the shipped map scenarios' own start and goal
from sepso_planner.engine.grid_map import GridMap, cell_capacity_for
from sepso_planner.engine.planner import Planner
from sepso_planner.engine.scene import Scene
from sepso_planner.nodes import planner_params as pp
from sepso_planner.nodes.engine_build import free_grid

NODE_RADIUS = pp.defaults()["robot_radius"]  # 0.08 m


def node_engine(grid: GridMap, device: str, compile_: bool, **changes) -> Planner:
    """The node's engine for ``grid``: its parameter defaults with use_map, 16 waypoints and the map's capacity.

    ``changes`` override node parameters by name (``particles``, ``robot_speed``, ...).
    """
    values = pp.defaults() | {
        "use_map": True, "waypoints": MAP_WAYPOINTS, "map_cell_capacity": cell_capacity_for(grid.occupied.size),
        "device": device, "compile": compile_} | changes
    return Planner(pp.engine_config(values, 64), pp.load_hyper(values))


def warmed(engine: Planner, grid: GridMap, radius: float) -> float:
    """Compile ``engine`` on the node's warm-up map (free, the size of ``grid``'s area); returns seconds."""
    return engine.warmup(Scene((), grid.bounds, radius, grid=free_grid(grid.bounds)))
