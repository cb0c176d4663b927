"""Scenario files (``config/scenarios/*.yaml``): a dynamic scene's initial state and motion limits.

All values are metres and metres per second.  Loading validates every field
and raises ``ValueError`` naming the file, the field and the problem; an
unknown field is an error too, so a misspelt one cannot silently fall back to
a default.  ``to_yaml`` writes a scenario back in the shipped files' layout.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Mapping

import yaml

from sepso_planner.engine.scene import Bounds, Disc, Obstacle
from sepso_planner.engine.shipped import SOURCE_CONFIG, shipped_file

from .map_file import load_map_yaml, occupancy_values, shipped_map

SCENARIO_DIR = SOURCE_CONFIG / "scenarios"

SCENARIO_FIELDS = ("name", "frame_dt", "occupancy_map", "map", "search_bounds", "obstacle_limits", "start", "goal",
                   "obstacles", "discs")
BOUNDS_FIELDS = ("xmin", "ymin", "xmax", "ymax")
POINT_FIELDS = ("position", "velocity")
OBSTACLE_FIELDS = ("id", "static", "velocity", "polygon")
DISC_FIELDS = ("id", "static", "velocity", "center", "radius")


@dataclass(frozen=True)
class MovingPoint:
    """A start or goal point with its velocity (m/s)."""

    position: tuple[float, float]
    velocity: tuple[float, float] = (0.0, 0.0)


@dataclass(frozen=True)
class Scenario:
    """Initial state of a dynamic scene and the limits its motion bounces off."""

    name: str
    map: Bounds  # the whole map (for drawing)
    search_bounds: Bounds  # start, goal and waypoints stay inside
    obstacle_limits: Bounds  # a moving obstacle turns back when a vertex leaves these
    start: MovingPoint
    goal: MovingPoint
    obstacles: tuple[Obstacle, ...]
    frame_dt: float = 1.0  # seconds of motion per paper frame
    discs: tuple[Disc, ...] = ()  # people and other round things; they bounce off obstacle_limits too
    occupancy_map: str = ""  # a map YAML (map_server's format): a shipped name or a path, as the file gave it
    occupancy: object = field(default=None, compare=False, repr=False)  # its sepso_sim.map_file.OccupancyValues

    @functools.cached_property
    def grid(self):
        """The occupancy map as the planner reads it by default (GridMap), or None."""
        return None if self.occupancy is None else self.occupancy.grid_map()


def _check_fields(data: Mapping, allowed: tuple[str, ...], where: str) -> None:
    unknown = sorted(str(k) for k in data if k not in allowed)
    if unknown:
        raise ValueError(f"{where}: unknown field {', '.join(unknown)} (allowed: {', '.join(allowed)})")


def _number(value, where: str) -> float:
    """A finite YAML number (``true`` and ``"1.5"`` are not numbers)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{where}: expected a number, got {value!r}")
    try:
        x = float(value)
    except OverflowError:
        x = math.inf
    if not math.isfinite(x):
        raise ValueError(f"{where}: non-finite value {value!r}")
    return x


def _bounds(data, where: str) -> Bounds:
    if not isinstance(data, Mapping):
        raise ValueError(f"{where}: expected a mapping with xmin, ymin, xmax, ymax")
    _check_fields(data, BOUNDS_FIELDS, where)
    missing = [k for k in BOUNDS_FIELDS if k not in data]
    if missing:
        raise ValueError(f"{where}: missing {missing[0]}")
    values = [_number(data[k], f"{where}.{k}") for k in BOUNDS_FIELDS]
    try:
        return Bounds(*values)
    except ValueError as exc:
        raise ValueError(f"{where}: {exc}") from exc


def _pair(data, where: str) -> tuple[float, float]:
    if not isinstance(data, (list, tuple)) or len(data) != 2:
        raise ValueError(f"{where}: expected [x, y]")
    return _number(data[0], f"{where}[0]"), _number(data[1], f"{where}[1]")


def _point(data, where: str) -> MovingPoint:
    if not isinstance(data, Mapping) or "position" not in data:
        raise ValueError(f"{where}: expected {{position: [x, y], velocity: [vx, vy]}}")
    _check_fields(data, POINT_FIELDS, where)
    return MovingPoint(_pair(data["position"], f"{where}.position"), _pair(data.get("velocity", [0, 0]), f"{where}.velocity"))


def _obstacle(data, where: str) -> Obstacle:
    if not isinstance(data, Mapping):
        raise ValueError(f"{where}: expected a mapping with id and polygon")
    for key in ("id", "polygon"):
        if key not in data:
            raise ValueError(f"{where}: missing {key}")
    _check_fields(data, OBSTACLE_FIELDS, where)
    polygon = data["polygon"]
    if not isinstance(polygon, list):
        raise ValueError(f"{where}.polygon: expected a list of [x, y]")
    vertices = [_pair(p, f"{where}.polygon[{i}]") for i, p in enumerate(polygon)]
    velocity = _pair(data.get("velocity", [0, 0]), f"{where}.velocity")
    static = data.get("static", False)
    if not isinstance(static, bool):
        raise ValueError(f"{where}.static: expected true or false, got {static!r}")
    try:
        return Obstacle(str(data["id"]), tuple(vertices), (0.0, 0.0) if static else velocity, static)
    except ValueError as exc:
        raise ValueError(f"{where}: {exc}") from exc


def _disc(data, where: str) -> Disc:
    if not isinstance(data, Mapping):
        raise ValueError(f"{where}: expected a mapping with id, center and radius")
    for key in ("id", "center", "radius"):
        if key not in data:
            raise ValueError(f"{where}: missing {key}")
    _check_fields(data, DISC_FIELDS, where)
    static = data.get("static", False)
    if not isinstance(static, bool):
        raise ValueError(f"{where}.static: expected true or false, got {static!r}")
    velocity = (0.0, 0.0) if static else _pair(data.get("velocity", [0, 0]), f"{where}.velocity")
    try:
        return Disc(str(data["id"]), _pair(data["center"], f"{where}.center"), _number(data["radius"], f"{where}.radius"),
                    velocity, static)
    except ValueError as exc:
        raise ValueError(f"{where}: {exc}") from exc


def parse(doc, source: str = "<scenario>") -> Scenario:
    """Build a ``Scenario`` from a loaded YAML document."""
    try:
        if not isinstance(doc, Mapping) or not isinstance(doc.get("scenario"), Mapping):
            raise ValueError("expected a top-level 'scenario' mapping")
        s = doc["scenario"]
        _check_fields(s, SCENARIO_FIELDS, "scenario")
        occupancy = _occupancy(s.get("occupancy_map"), source)
        s = {**s, "map": s.get("map", _bounds_dict(occupancy))} if occupancy is not None else s
        for key in ("map", "start", "goal", "obstacles"):
            if key not in s:
                raise ValueError(f"scenario.{key}: missing")
        map_bounds = _bounds(s["map"], "scenario.map")
        if not isinstance(s["obstacles"], list):
            raise ValueError("scenario.obstacles: expected a list")
        obstacles = tuple(_obstacle(o, f"scenario.obstacles[{i}]") for i, o in enumerate(s["obstacles"]))
        if not isinstance(s.get("discs", []), list):
            raise ValueError("scenario.discs: expected a list")
        discs = tuple(_disc(d, f"scenario.discs[{i}]") for i, d in enumerate(s.get("discs", [])))
        ids = [o.id for o in obstacles] + [d.id for d in discs]
        if len(set(ids)) != len(ids):
            raise ValueError(f"scenario.obstacles: duplicate ids {sorted({i for i in ids if ids.count(i) > 1})}")
        frame_dt = _number(s.get("frame_dt", 1.0), "scenario.frame_dt")
        if frame_dt <= 0:
            raise ValueError(f"scenario.frame_dt: must be > 0, got {frame_dt}")
        search = _bounds(s.get("search_bounds", s["map"]), "scenario.search_bounds")
        scenario = Scenario(
            name=str(s.get("name", Path(source).stem)),
            map=map_bounds,
            search_bounds=search,
            obstacle_limits=_bounds(s.get("obstacle_limits", s["map"]), "scenario.obstacle_limits"),
            start=_point(s["start"], "scenario.start"),
            goal=_point(s["goal"], "scenario.goal"),
            obstacles=obstacles,
            frame_dt=frame_dt,
            discs=discs,
            occupancy_map=str(s.get("occupancy_map", "")),
            occupancy=occupancy,
        )
        for name, p in (("start", scenario.start), ("goal", scenario.goal)):
            if not search.contains(*p.position):
                raise ValueError(f"scenario.{name}.position: {p.position} is outside search_bounds")
        _check_moving_inside(scenario)
        _check_clear_of_the_map(scenario)
        return scenario
    except ValueError as exc:
        raise ValueError(f"{source}: {exc}") from exc


def _occupancy(value, source: str):
    """The occupancy values of ``occupancy_map`` (a shipped map name, or a path relative to the scenario file)."""
    if value is None:
        return None
    if not isinstance(value, str) or not value:
        raise ValueError(f"scenario.occupancy_map: expected a map name or a YAML path, got {value!r}")
    path = Path(value)
    if not path.suffix:
        try:
            path = shipped_map(value)
        except FileNotFoundError as exc:
            raise ValueError(f"scenario.occupancy_map: {exc}") from exc
    elif not path.is_absolute():
        path = Path(source).parent / path
    try:
        return occupancy_values(load_map_yaml(path))
    except ValueError as exc:
        raise ValueError(f"scenario.occupancy_map: {exc}") from exc


def _check_clear_of_the_map(scenario: Scenario) -> None:
    """On a map, start, goal, every obstacle's vertices and every disc's centre start on free cells."""
    grid = scenario.grid
    if grid is None:
        return
    def free(x, y):
        cell = grid.cell_of(x, y)
        return cell is not None and not grid.occupied[cell]
    for name in ("start", "goal"):
        if not free(*getattr(scenario, name).position):
            raise ValueError(f"scenario.{name}.position: on an occupied or unknown map cell")
    for i, o in enumerate(scenario.obstacles):
        if not all(free(x, y) for x, y in o.polygon):
            raise ValueError(f"scenario.obstacles[{i}]: {o.id!r} starts on occupied map cells")
    for i, d in enumerate(scenario.discs):
        cell = grid.cell_of(*d.center)
        if cell is None or grid.clearance[cell] < d.radius:
            raise ValueError(f"scenario.discs[{i}]: {d.id!r} starts overlapping occupied map cells")


def _bounds_dict(occupancy) -> dict:
    b = occupancy.grid_map().bounds
    return {"xmin": b.xmin, "ymin": b.ymin, "xmax": b.xmax, "ymax": b.ymax}


def _check_moving_inside(scenario: Scenario) -> None:
    """A moving obstacle must start inside the obstacle limits, or it would turn back every frame."""
    lim = scenario.obstacle_limits
    for i, o in enumerate(scenario.obstacles):
        if not o.static and not all(lim.contains(x, y) for x, y in o.polygon):
            raise ValueError(f"scenario.obstacles[{i}]: moving obstacle {o.id!r} starts outside obstacle_limits")
    for i, d in enumerate(scenario.discs):
        (x, y), r = d.center, d.radius
        if not d.static and not (lim.contains(x - r, y - r) and lim.contains(x + r, y + r)):
            raise ValueError(f"scenario.discs[{i}]: moving disc {d.id!r} starts outside obstacle_limits")


def to_yaml(scenario: Scenario, comment: str = "") -> str:
    """The scenario as YAML in the shipped files' layout, ``comment`` lines first; ``parse`` reads it back equal."""
    def bounds(b: Bounds) -> dict:
        return {"xmin": b.xmin, "ymin": b.ymin, "xmax": b.xmax, "ymax": b.ymax}

    def point(p: MovingPoint) -> dict:
        return {"position": list(p.position), "velocity": list(p.velocity)}

    fields = {"map": bounds(scenario.map), "search_bounds": bounds(scenario.search_bounds),
              "obstacle_limits": bounds(scenario.obstacle_limits), "start": point(scenario.start),
              "goal": point(scenario.goal)}
    lines = [f"# {line}".rstrip() for line in comment.splitlines()]
    lines += ["scenario:", f"  name: {_flow(scenario.name)}", f"  frame_dt: {_flow(scenario.frame_dt)}"]
    if scenario.occupancy_map:
        lines.append(f"  occupancy_map: {_flow(scenario.occupancy_map)}")
    lines += [f"  {key}: {_flow(value)}" for key, value in fields.items()]
    lines.append("  obstacles:")
    lines += [
        "    - " + _flow({"id": o.id, "static": o.static, "velocity": list(o.velocity),
                         "polygon": [list(p) for p in o.polygon]})
        for o in scenario.obstacles
    ]
    if scenario.discs:
        lines.append("  discs:")
        lines += ["    - " + _flow({"id": d.id, "static": d.static, "velocity": list(d.velocity), "center": list(d.center),
                                    "radius": d.radius}) for d in scenario.discs]
    return "\n".join(lines) + "\n"


def _flow(value) -> str:
    """``value`` as one line of flow-style YAML (dumped inside a list, so a scalar gets no document end)."""
    return yaml.safe_dump([value], default_flow_style=True, width=math.inf, sort_keys=False).strip()[1:-1]


def load(name_or_path: str | Path) -> Scenario:
    """Load a scenario by file path or by the name of a shipped one (``paper``)."""
    path = Path(name_or_path)
    if not path.suffix:
        path = _shipped(str(name_or_path))
    try:
        doc = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise ValueError(f"{path}: cannot read scenario: {exc}") from exc
    return parse(doc, str(path))


def _shipped(name: str) -> Path:
    try:
        return shipped_file("scenarios", f"{name}.yaml", what="scenario")
    except FileNotFoundError as exc:
        raise ValueError(f"no shipped scenario named {name!r}: {exc}") from exc
