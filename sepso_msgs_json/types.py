"""The obstacle message as typed values, and the one error its codec raises.

These are plain frozen records: ``codec.decode`` builds them only from checked
data, and ``codec.encode`` checks them again before writing, so a record built
by hand cannot reach the wire unchecked.
"""

from __future__ import annotations

from dataclasses import dataclass, field

NANOSECONDS_PER_SECOND = 1_000_000_000


class ObstacleMessageError(ValueError):
    """A document that is not a valid obstacle message.

    ``field`` is the path of the offending value (``obstacles[2].polygon[1]``,
    ``header.stamp.sec``; ``""`` is the document itself) and ``reason`` says
    what is wrong with it.
    """

    def __init__(self, field: str, reason: str):
        self.field = field
        self.reason = reason
        super().__init__(f"obstacle message: {field or '(document)'}: {reason}")


@dataclass(frozen=True)
class Stamp:
    """A time as ROS ``builtin_interfaces/Time``: whole seconds and nanoseconds."""

    sec: int
    nanosec: int

    @classmethod
    def from_seconds(cls, seconds: float) -> "Stamp":
        """The stamp of a time in seconds (the simulator's clock), to the nanosecond."""
        total = round(seconds * NANOSECONDS_PER_SECOND)
        return cls(total // NANOSECONDS_PER_SECOND, total % NANOSECONDS_PER_SECOND)

    def to_seconds(self) -> float:
        return self.sec + self.nanosec / NANOSECONDS_PER_SECOND


@dataclass(frozen=True)
class Header:
    """When the obstacles were seen and the frame their coordinates are in."""

    stamp: Stamp
    frame_id: str


@dataclass(frozen=True)
class ObstacleMsg:
    """One simple polygon (metres) moving at ``velocity`` (m/s); static ones do not move.

    ``engine`` is the engine obstacle ``decode`` checked it as, kept so that
    building the planning scene does not check the same polygon again.
    """

    id: str
    polygon: tuple[tuple[float, float], ...]
    velocity: tuple[float, float]
    static: bool
    engine: object = field(default=None, compare=False, repr=False)  # sepso_planner.engine.scene.Obstacle | None


@dataclass(frozen=True)
class DiscMsg:
    """A disc (a person, as trackers report them): ``center`` and ``radius`` in metres, moving at ``velocity`` (m/s).

    ``engine`` is the engine disc ``decode`` checked it as.
    """

    id: str
    center: tuple[float, float]
    radius: float
    velocity: tuple[float, float]
    static: bool
    engine: object = field(default=None, compare=False, repr=False)  # sepso_planner.engine.scene.Disc | None


@dataclass(frozen=True)
class ObstacleArray:
    """Every obstacle known at ``header.stamp``: polygons, and (from version 2) discs."""

    header: Header
    obstacles: tuple[ObstacleMsg, ...]
    discs: tuple[DiscMsg, ...] = ()


class TooManyEdges(ObstacleMessageError):
    """A document with more edge rows (polygon edges, one per disc) than the receiver plans with, refused unchecked.

    ``header`` is the document's (checked) header, so the refusal can name the frame.
    """

    def __init__(self, header: "Header", edges: int, limit: int):
        self.header, self.edges, self.limit = header, edges, limit
        super().__init__("obstacles", f"{edges} edges (polygon edges and discs), more than max_edges {limit}")
