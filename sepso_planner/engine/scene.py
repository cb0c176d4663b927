"""The planning scene: polygon and disc obstacles, map bounds and robot radius.

A ``Scene`` is built from plain Python data, validated once, and turned into
padded tensors (``SceneTensors``) whose shapes depend only on a capacity, so a
compiled planner never recompiles while the obstacle set changes within it.
The capacity counts rows: one per polygon edge and one per disc.
"""

from __future__ import annotations

import functools
import math
from array import array
from dataclasses import dataclass, field
from typing import Iterable, Mapping, Sequence

import numpy as np
import torch

from .geometry import Edges

MAX_VERTICES = 256
MAX_OBSTACLES = 4096
MAX_COORDINATE = 1.0e5  # metres; beyond this float32 loses centimetres
MIN_AREA = 1e-10  # m^2
# Vertices closer than this (metres), or equal once rounded to the kernel's float32, are one vertex:
# far below geometry.CONTACT_TOLERANCE, so merging them never makes the exact check less strict.
MERGE_DISTANCE = 1e-9


@dataclass(frozen=True)
class Bounds:
    """Axis-aligned rectangle (metres) that holds start, goal and every waypoint."""

    xmin: float
    ymin: float
    xmax: float
    ymax: float

    def __post_init__(self):
        values = (self.xmin, self.ymin, self.xmax, self.ymax)
        if not all(math.isfinite(v) for v in values):
            raise ValueError(f"bounds: non-finite value in {values}")
        if not (self.xmax > self.xmin and self.ymax > self.ymin):
            raise ValueError(f"bounds: empty rectangle {values}")
        if max(abs(v) for v in values) > MAX_COORDINATE:
            raise ValueError(f"bounds: coordinates beyond {MAX_COORDINATE} m")

    def contains(self, x: float, y: float) -> bool:
        """True if (x, y) lies in the closed rectangle."""
        return self.xmin <= x <= self.xmax and self.ymin <= y <= self.ymax

    @property
    def lower(self) -> tuple[float, float]:
        return (self.xmin, self.ymin)

    @property
    def upper(self) -> tuple[float, float]:
        return (self.xmax, self.ymax)


@dataclass(frozen=True)
class Obstacle:
    """A simple polygon (convex or not) with a velocity in m/s."""

    id: str
    polygon: tuple[tuple[float, float], ...]
    velocity: tuple[float, float] = (0.0, 0.0)
    static: bool = False

    def __post_init__(self):
        object.__setattr__(self, "id", str(self.id))
        object.__setattr__(self, "polygon", merge_twin_vertices(tuple((float(x), float(y)) for x, y in self.polygon)))
        object.__setattr__(self, "velocity", tuple(float(v) for v in self.velocity))
        _validate_obstacle(self)

    @classmethod
    def from_dict(cls, data: Mapping) -> "Obstacle":
        """Build from ``{"id", "polygon", "velocity"?, "static"?}``."""
        return cls(
            id=data["id"],
            polygon=data["polygon"],
            velocity=data.get("velocity", (0.0, 0.0)),
            static=bool(data.get("static", False)),
        )


@dataclass(frozen=True)
class Disc:
    """A disc obstacle (a person or a robot, as trackers report them): centre and radius in m, velocity in m/s."""

    id: str
    center: tuple[float, float]
    radius: float
    velocity: tuple[float, float] = (0.0, 0.0)
    static: bool = False

    def __post_init__(self):
        object.__setattr__(self, "id", str(self.id))
        object.__setattr__(self, "center", tuple(float(c) for c in self.center))
        object.__setattr__(self, "radius", float(self.radius))
        object.__setattr__(self, "velocity", tuple(float(v) for v in self.velocity))
        _validate_disc(self)

    @classmethod
    def from_dict(cls, data: Mapping) -> "Disc":
        """Build from ``{"id", "center", "radius", "velocity"?, "static"?}``."""
        return cls(data["id"], data["center"], data["radius"], data.get("velocity", (0.0, 0.0)),
                   bool(data.get("static", False)))

    def moved(self, dt: float) -> "Disc":
        """This disc ``dt`` seconds on at its velocity."""
        (x, y), (vx, vy) = self.center, self.velocity
        return Disc(self.id, (x + vx * dt, y + vy * dt), self.radius, self.velocity, self.static)


def _validate_disc(disc: Disc) -> None:
    """Raise ``ValueError`` naming the disc and the reason it is unusable."""
    where = f"disc {disc.id!r}"
    if len(disc.center) != 2 or len(disc.velocity) != 2:
        raise ValueError(f"{where}: center and velocity must be (x, y) pairs")
    values = (*disc.center, *disc.velocity, disc.radius)
    if not all(math.isfinite(v) for v in values):
        raise ValueError(f"{where}: non-finite center, radius or velocity")
    if max(abs(v) for v in values) > MAX_COORDINATE:
        raise ValueError(f"{where}: center, radius or velocity beyond {MAX_COORDINATE}")
    if not disc.radius > 0:
        raise ValueError(f"{where}: radius must be > 0, got {disc.radius}")
    if disc.static and disc.velocity != (0.0, 0.0):
        raise ValueError(f"{where}: a static disc must have velocity (0, 0)")


def merge_twin_vertices(polygon: tuple[tuple[float, float], ...]) -> tuple[tuple[float, float], ...]:
    """``polygon`` without each vertex that twins the one kept before it (the closing pair included).

    Twins (``MERGE_DISTANCE`` apart, or equal in float32, as shapely's ``split``
    leaves them) would be a zero-length edge on the planning device.  Returns
    ``polygon`` itself when it has none.
    """
    if len(polygon) < 2:
        return polygon
    f32 = array("f", [c for xy in polygon for c in xy])
    rounded = list(zip(f32[0::2], f32[1::2]))

    def twins(i: int, j: int) -> bool:
        (ax, ay), (bx, by) = polygon[i], polygon[j]
        return rounded[i] == rounded[j] or (abs(ax - bx) <= MERGE_DISTANCE and abs(ay - by) <= MERGE_DISTANCE)

    kept = [0]
    for k in range(1, len(polygon)):
        if not twins(k, kept[-1]):
            kept.append(k)
    while len(kept) > 1 and twins(kept[-1], kept[0]):
        kept.pop()
    return polygon if len(kept) == len(polygon) else tuple(polygon[k] for k in kept)


def signed_area(polygon: Sequence[tuple[float, float]]) -> float:
    """Shoelace area of a polygon given as ``(x, y)`` pairs; positive when counter-clockwise.

    Plain Python: obstacles are small polygons checked on every frame, and
    for them this is several times cheaper than converting to numpy.
    """
    total = 0.0
    (px, py) = polygon[-1]
    for x, y in polygon:
        total += px * y - x * py
        px, py = x, y
    return 0.5 * total


def _is_strictly_convex(poly: tuple[tuple[float, float], ...]) -> bool:
    """True if every turn has the same sign and the turns add up to one full turn.

    Plain Python on purpose: most obstacles are small convex polygons, and for
    them this is far cheaper than the all-pairs test in numpy.  The turn sum
    rules out star polygons, whose turns share a sign but wind twice.
    """
    n = len(poly)
    turns = []
    for k in range(n):
        (ax, ay), (bx, by), (cx, cy) = poly[k - 1], poly[k], poly[(k + 1) % n]
        ux, uy, vx, vy = bx - ax, by - ay, cx - bx, cy - by
        turns.append(math.atan2(ux * vy - uy * vx, ux * vx + uy * vy))
    same_sign = all(t > 0 for t in turns) or all(t < 0 for t in turns)
    return same_sign and abs(abs(sum(turns)) - 2 * math.pi) < 1e-6


@functools.lru_cache(maxsize=64)
def _edge_pair_triangles(n: int) -> np.ndarray:
    """Vertex indices ``(3, 4, K)`` of the triangles abc, abd, cda, cdb for every pair of
    non-adjacent edges ab, cd of an n-gon: their orientations decide whether the two edges meet."""
    i, j = np.triu_indices(n, k=2)  # pairs i < j - 1: never the same or consecutive edges
    keep = ~((i == 0) & (j == n - 1))  # edge 0 and edge n-1 share vertex 0
    a, c = i[keep], j[keep]
    b, d = (a + 1) % n, (c + 1) % n
    return np.stack([np.stack([a, a, c, c]), np.stack([b, b, d, d]), np.stack([c, d, a, b])])


def _is_simple(poly: np.ndarray) -> bool:
    """True if no two non-adjacent edges of the closed polygon ``(n, 2)`` share a point.

    All edge pairs at once, each as four orientation tests; touching and
    collinear overlap count as a crossing.  A message's polygons are checked
    on every frame, so the rare touching test runs only when some triangle is flat.
    """
    o, p, q = _edge_pair_triangles(len(poly))  # (4, K) each: triangle o-p-q
    x, y = poly[:, 0], poly[:, 1]
    ox, oy, px, py, qx, qy = x[o], y[o], x[p], y[p], x[q], y[q]
    turn = (px - ox) * (qy - oy) - (py - oy) * (qx - ox)  # (4, K) twice the signed areas
    if ((turn[0] * turn[1] < 0) & (turn[2] * turn[3] < 0)).any():
        return False  # a proper crossing
    flat = turn == 0
    if not flat.any():
        return True
    # q on the line through o and p touches the edge o-p if it lies within the edge's bounding box
    within = (np.minimum(ox, px) <= qx) & (qx <= np.maximum(ox, px)) & (np.minimum(oy, py) <= qy) & (qy <= np.maximum(oy, py))
    return not (flat & within).any()


def _validate_obstacle(obs: Obstacle) -> None:
    """Raise ``ValueError`` naming the obstacle and the reason it is unusable."""
    where = f"obstacle {obs.id!r}"
    n = len(obs.polygon)
    if n < 3:
        raise ValueError(f"{where}: polygon has {n} distinct vertices, at least 3 distinct vertices are needed")
    if n > MAX_VERTICES:
        raise ValueError(f"{where}: polygon has {n} vertices, at most {MAX_VERTICES} are allowed")
    if len(obs.velocity) != 2:
        raise ValueError(f"{where}: velocity must be (vx, vy)")
    values = [c for xy in obs.polygon for c in xy] + list(obs.velocity)
    if not all(math.isfinite(v) for v in values):
        raise ValueError(f"{where}: non-finite coordinate or velocity")
    if max(abs(v) for v in values) > MAX_COORDINATE:
        raise ValueError(f"{where}: coordinate or velocity beyond {MAX_COORDINATE}")
    if abs(signed_area(obs.polygon)) < MIN_AREA:
        raise ValueError(f"{where}: polygon has zero area")
    if not (_is_strictly_convex(obs.polygon) or _is_simple(np.asarray(obs.polygon, dtype=np.float64))):
        raise ValueError(f"{where}: polygon edges cross each other (not a simple polygon)")


@dataclass(frozen=True)
class SceneTensors:
    """Obstacle rows as padded tensors on one device.

    ``edges`` holds the edges of counter-clockwise polygons, then one
    zero-length row per disc (its centre, ``reach`` its radius); rows past
    the real ones are zero-length and not ``valid``.  ``E`` is the capacity,
    fixed per planner.  ``edge_v`` is the velocity of each row's obstacle
    (zero on padding).
    """

    edges: Edges  # E rows
    num_edges: int  # real rows
    edge_v: torch.Tensor  # (E, 2) m/s


@dataclass(frozen=True)
class Scene:
    """Polygon and disc obstacles, bounds and robot radius for one planning call (metres)."""

    obstacles: tuple[Obstacle, ...]
    bounds: Bounds
    robot_radius: float = 0.0
    discs: tuple[Disc, ...] = ()
    grid: object = None  # sepso_planner.engine.grid_map.GridMap: the static map, or None
    _ids: frozenset = field(default=frozenset(), init=False, repr=False, compare=False)

    def __post_init__(self):
        obstacles = tuple(o if isinstance(o, Obstacle) else Obstacle.from_dict(o) for o in self.obstacles)
        object.__setattr__(self, "obstacles", obstacles)
        discs = tuple(d if isinstance(d, Disc) else Disc.from_dict(d) for d in self.discs)
        object.__setattr__(self, "discs", discs)
        if not isinstance(self.bounds, Bounds):
            object.__setattr__(self, "bounds", Bounds(*self.bounds))
        if len(obstacles) + len(discs) > MAX_OBSTACLES:
            raise ValueError(f"scene: {len(obstacles) + len(discs)} obstacles, at most {MAX_OBSTACLES} are allowed")
        ids = [o.id for o in obstacles] + [d.id for d in discs]
        if len(set(ids)) != len(ids):
            dup = sorted({i for i in ids if ids.count(i) > 1})
            raise ValueError(f"scene: duplicate obstacle ids {dup}")
        r = float(self.robot_radius)
        if not math.isfinite(r) or r < 0:
            raise ValueError(f"scene: robot_radius must be finite and >= 0, got {self.robot_radius}")
        object.__setattr__(self, "robot_radius", r)

    @property
    def num_edges(self) -> int:
        """Rows the scene needs: one per polygon edge, one per disc."""
        return sum(len(o.polygon) for o in self.obstacles) + len(self.discs)

    def bounding_circles(self) -> np.ndarray:
        """``(M, 5)`` circles ``(x, y, reach, vx, vy)``, one round each polygon (its vertices' mean) and each disc.

        The velocity is the obstacle's, m/s: a route that must stay off where
        a mover will be (:func:`~sepso_planner.engine.grid_route.swept`) needs it.
        """
        circles = []
        for obs in self.obstacles:
            vertices = np.asarray(obs.polygon, dtype=np.float64)  # (V, 2)
            centre = vertices.mean(axis=0)
            circles.append((*centre, float(np.linalg.norm(vertices - centre, axis=1).max()), *obs.velocity))
        circles += [(*d.center, d.radius, *d.velocity) for d in self.discs]
        return np.array(circles, dtype=np.float64).reshape(-1, 5)

    def edges(self, moving_only: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Rows start ``(E, 2)``, end ``(E, 2)``, obstacle velocity ``(E, 2)`` and reach ``(E,)``.

        Polygon edges come first, each polygon counter-clockwise, reach 0;
        then one zero-length row per disc at its centre, reach its radius.
        ``moving_only`` keeps the obstacles with a non-zero velocity.
        """
        kept = [o for o in self.obstacles if not (moving_only and o.velocity == (0.0, 0.0))]
        sizes = np.array([len(o.polygon) for o in kept], dtype=np.int64)  # (O,)
        vertices = np.array([xy for o in kept for xy in o.polygon], dtype=np.float64).reshape(-1, 2)  # (V, 2)
        # Each polygon's rows as index arithmetic on the flat vertices (one numpy pass, not one per polygon):
        # vertex i of a polygon of n at offset o starts a row ending at vertex i + 1 (mod n); a clockwise
        # polygon is walked backwards, vertex n - 1 - i first.
        offset = np.repeat(np.cumsum(sizes) - sizes, sizes)  # (V,)
        n = np.repeat(sizes, sizes)  # (V,)
        i = np.arange(len(vertices)) - offset
        following = (i + 1) % n
        clockwise = np.repeat([signed_area(o.polygon) < 0 for o in kept], sizes).astype(bool)  # (V,)
        first = np.where(clockwise, n - 1 - i, i)
        last = np.where(clockwise, n - 1 - following, following)
        velocities = np.repeat(np.array([o.velocity for o in kept], dtype=np.float64).reshape(-1, 2), sizes, axis=0)
        discs = [d for d in self.discs if not (moving_only and d.velocity == (0.0, 0.0))]
        centres = np.array([d.center for d in discs], dtype=np.float64).reshape(-1, 2)  # (K, 2)
        reach = np.concatenate([np.zeros(len(vertices)), [d.radius for d in discs]])  # (E,)
        disc_v = np.array([d.velocity for d in discs], dtype=np.float64).reshape(-1, 2)
        return (np.concatenate([vertices[offset + first], centres]), np.concatenate([vertices[offset + last], centres]),
                np.concatenate([velocities, disc_v]), reach)

    def to_tensors(
        self, capacity: int, device: torch.device | str, dtype=torch.float32, moving_only: bool = False,
        grid_samples: int = 16, grid_capacity: int | None = None,
    ) -> SceneTensors:
        """Pad the rows (of the moving obstacles only, if ``moving_only``) to ``capacity`` on ``device``.

        The map, if any and not ``moving_only``, comes along as a clearance grid
        of ``grid_capacity`` cells sampled ``grid_samples`` times per path segment.
        """
        starts, ends, velocities, reach = self.edges(moving_only)
        e = len(starts)
        if e > capacity:
            raise ValueError(f"scene: {e} obstacle edges exceed the planner's capacity {capacity}")
        c, d, v, r = np.zeros((capacity, 2)), np.zeros((capacity, 2)), np.zeros((capacity, 2)), np.zeros(capacity)
        c[:e], d[:e], v[:e], r[:e] = starts, ends, velocities, reach
        c[e:] = d[e:] = (self.bounds.xmin, self.bounds.ymin)
        valid = np.arange(capacity) < e
        as_t = lambda a: torch.as_tensor(a, dtype=dtype, device=device)  # noqa: E731
        grid = None if moving_only or self.grid is None else self.grid.field(device, dtype, grid_samples, grid_capacity)
        return SceneTensors(Edges(as_t(c), as_t(d), torch.as_tensor(valid, device=device), as_t(r), grid), e, as_t(v))

    def moved(self, dt: float) -> "Scene":
        """The scene after every obstacle moved ``dt`` seconds at its velocity."""
        obstacles = tuple(
            Obstacle(o.id, tuple((x + o.velocity[0] * dt, y + o.velocity[1] * dt) for x, y in o.polygon),
                     o.velocity, o.static)
            for o in self.obstacles
        )
        return Scene(obstacles, self.bounds, self.robot_radius, tuple(d.moved(dt) for d in self.discs), self.grid)


def edge_capacity_for(num_edges: int, minimum: int = 16) -> int:
    """Smallest power of two >= ``num_edges`` (and >= ``minimum``): the padding of a compiled engine's tensors."""
    cap = minimum
    while cap < num_edges:
        cap *= 2
    return cap


def scene_from_dicts(obstacles: Iterable[Mapping], bounds: Sequence[float], robot_radius: float = 0.0,
                     discs: Iterable[Mapping] = ()) -> Scene:
    """Convenience constructor from plain dictionaries and ``(xmin, ymin, xmax, ymax)``."""
    return Scene(tuple(Obstacle.from_dict(o) for o in obstacles), Bounds(*bounds), robot_radius,
                 tuple(Disc.from_dict(d) for d in discs))
