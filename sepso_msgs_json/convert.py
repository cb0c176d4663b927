"""Conversions between obstacle messages and the engine's ``Obstacle``/``Scene``.

The engine's own ``Obstacle`` validation decides which polygons are usable, so
the message and the planner can never disagree about a shape.
"""

from __future__ import annotations

from typing import Iterable, Sequence

from sepso_planner.engine.scene import Bounds, Disc, Obstacle, Scene

from .types import DiscMsg, Header, ObstacleArray, ObstacleMessageError, ObstacleMsg, Stamp


def to_engine_obstacle(msg: ObstacleMsg, field: str) -> Obstacle:
    """The engine obstacle of ``msg`` (the one ``decode`` checked, if any); a refusal is reported at ``field``."""
    if msg.engine is not None:
        return msg.engine
    try:
        return Obstacle(msg.id, msg.polygon, msg.velocity, msg.static)
    except (TypeError, ValueError) as exc:
        raise ObstacleMessageError(field, f"unusable obstacle: {exc}") from exc


def to_engine_disc(msg: DiscMsg, field: str) -> Disc:
    """The engine disc of ``msg`` (the one ``decode`` checked, if any); a refusal is reported at ``field``."""
    if msg.engine is not None:
        return msg.engine
    try:
        return Disc(msg.id, msg.center, msg.radius, msg.velocity, msg.static)
    except (TypeError, ValueError) as exc:
        raise ObstacleMessageError(field, f"unusable disc: {exc}") from exc


def to_scene(array: ObstacleArray, bounds: Bounds | Sequence[float], robot_radius: float, grid=None) -> Scene:
    """A planning scene of the message's obstacles in ``bounds`` (metres), on the map ``grid`` if given (a ``GridMap``).

    Raises ``ObstacleMessageError`` for an obstacle the engine refuses (never
    for one that ``decode`` returned) and ``ValueError`` for bad ``bounds`` or
    ``robot_radius`` (or duplicate ids in an array built by hand).
    """
    obstacles = tuple(to_engine_obstacle(m, f"obstacles[{i}]") for i, m in enumerate(array.obstacles))
    discs = tuple(to_engine_disc(m, f"discs[{i}]") for i, m in enumerate(array.discs))
    return Scene(obstacles, bounds, robot_radius, discs, grid)


def from_obstacles(obstacles: Iterable[Obstacle], stamp: Stamp, frame_id: str, discs: Iterable[Disc] = ()) -> ObstacleArray:
    """The message of engine obstacles (and discs) seen at ``stamp`` in ``frame_id`` (the simulator publishes this)."""
    polygons = tuple(ObstacleMsg(o.id, o.polygon, o.velocity, o.static) for o in obstacles)
    return ObstacleArray(Header(stamp, frame_id), polygons, tuple(DiscMsg(d.id, d.center, d.radius, d.velocity, d.static)
                                                                  for d in discs))
