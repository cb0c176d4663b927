"""A robot's map as the planner uses it: occupied cells, and a conservative clearance for every cell.

The map arrives as ``nav_msgs/OccupancyGrid`` values (row-major, row 0 at
the origin's y, -1 unknown, 0-100 occupancy).  ``GridMap.from_values`` checks
it and thresholds it; ``clearance()`` is the distance transform the static
check samples.

Why a distance transform and not wall polygons: a map of a building has
thousands of wall edges, and the polygon kernel pays for every edge on every
segment of every particle.  Sampling a clearance grid costs the same however
many walls there are.  The grid value of a cell is a lower bound of the
distance from *any point in that cell* to *any point of any occupied cell*:
the distance between the two cell centres (exact Euclidean transform) less
one cell diagonal (half for each end).  A segment is then free of the
inflated map if every one of ``K`` evenly spaced samples along it has a
clearance above ``radius + spacing / 2``: clearance is 1-Lipschitz, and every
point of the segment is within half a spacing of a sample.  That is the whole
proof that the check is conservative; ``test/test_grid_map.py`` checks it
against the grid itself.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import torch
from scipy import ndimage

from .geometry import GridField
from .scene import MAX_COORDINATE, Bounds, edge_capacity_for

MAX_CELLS = 1 << 24  # 16 M cells (4096 x 4096): 64 MiB of float32 clearance
OCCUPIED_THRESHOLD = 65  # occupancy values at or above this are obstacles (map_server writes 100)


class MapError(ValueError):
    """A map the planner cannot use: ``field`` names the offending part (``info.width``), ``reason`` says why."""

    def __init__(self, field: str, reason: str):
        self.field, self.reason = field, reason
        super().__init__(f"map: {field}: {reason}")


@dataclass(frozen=True, eq=False)
class GridMap:
    """Occupied cells ``(H, W)`` of a map whose cell ``(0, 0)`` has its lower-left corner at ``origin`` (metres)."""

    occupied: np.ndarray  # (H, W) bool, row 0 at the bottom (the lowest y)
    resolution: float  # metres per cell
    origin: tuple[float, float]

    @classmethod
    def from_values(cls, values, width: int, height: int, resolution: float, origin: tuple[float, float, float],
                    occupied_threshold: int = OCCUPIED_THRESHOLD, unknown_is_occupied: bool = True) -> "GridMap":
        """The map of OccupancyGrid ``values`` (``width·height`` of them, -1 or 0-100); raises ``MapError``.

        ``origin`` is ``(x, y, yaw)`` of cell (0, 0); only yaw 0 is supported
        (map_server writes what the YAML says; a rotated map would need a
        rotated lookup).  Cells at or above ``occupied_threshold``, and
        unknown ones if ``unknown_is_occupied``, are obstacles.
        """
        _check_size(width, height)
        data = np.asarray(values)
        if data.ndim != 1 or data.size != width * height:
            raise MapError("data", f"has {data.size} values, width x height is {width * height}")
        res = float(resolution)
        if not (math.isfinite(res) and res > 0):
            raise MapError("info.resolution", f"must be a finite number > 0, got {resolution!r}")
        x, y, yaw = (float(v) for v in origin)
        if not all(math.isfinite(v) for v in (x, y, yaw)):
            raise MapError("info.origin", f"non-finite origin {(x, y, yaw)}")
        if abs(math.remainder(yaw, 2 * math.pi)) > 1e-9:
            raise MapError("info.origin.orientation", f"a rotated map (yaw {yaw:.6g} rad) is not supported; rotate it to yaw 0")
        if max(abs(x), abs(y), abs(x + width * res), abs(y + height * res)) > MAX_COORDINATE:
            raise MapError("info.origin", f"the map reaches beyond ±{MAX_COORDINATE:g} m")
        if not 0 < occupied_threshold <= 100:
            raise MapError("occupied_threshold", f"must be in 1..100, got {occupied_threshold}")
        grid = data.astype(np.int16).reshape(height, width)
        occupied = grid >= occupied_threshold
        if unknown_is_occupied:
            occupied |= grid < 0
        return cls(occupied, res, (x, y))

    @property
    def shape(self) -> tuple[int, int]:
        return self.occupied.shape

    @property
    def bounds(self) -> Bounds:
        """The rectangle the map covers (metres)."""
        h, w = self.shape
        x, y = self.origin
        return Bounds(x, y, x + w * self.resolution, y + h * self.resolution)

    @functools.cached_property
    def clearance(self) -> np.ndarray:
        """``(H, W)`` float32 metres: a lower bound of the distance from any point of each cell to any occupied cell.

        0 on occupied cells; everything beyond the map counts as occupied too,
        so a path never leaves it.  Costs one exact Euclidean distance
        transform (scipy) of the grid padded by a ring of occupied cells.
        """
        padded = np.pad(~self.occupied, 1, constant_values=False)  # (H + 2, W + 2) True where free
        centres = ndimage.distance_transform_edt(padded)[1:-1, 1:-1]  # cells to the nearest occupied centre
        return np.maximum((centres - math.sqrt(2.0)) * self.resolution, 0.0).astype(np.float32)

    def field(self, device, dtype=torch.float32, samples: int = 16, capacity: int | None = None) -> GridField:
        """The clearance grid on ``device``, padded to ``capacity`` cells (None: the next power of two); built once.

        Raises ``MapError`` if the map has more cells than ``capacity``.
        """
        key = (str(device), dtype, int(samples), capacity)
        cached = self._fields.get(key)
        if cached is None:
            cells = self.clearance.size
            if capacity is not None and cells > capacity:
                raise MapError("info", f"{cells} cells, more than the engines' map_cell_capacity {capacity}")
            flat = np.zeros(capacity or cell_capacity_for(cells), dtype=np.float32)
            flat[:cells] = self.clearance.reshape(-1)
            scalar = lambda v: torch.tensor(float(v), dtype=dtype, device=device)  # noqa: E731
            h, w = self.shape
            cached = GridField(torch.as_tensor(flat, dtype=dtype, device=device),
                               torch.tensor(self.origin, dtype=dtype, device=device), scalar(1.0 / self.resolution),
                               scalar(w), scalar(h), int(samples))
            self._fields[key] = cached
        return cached

    @functools.cached_property
    def _fields(self) -> dict:
        return {}

    def centre_of(self, row: int, col: int) -> np.ndarray:
        """The ``(x, y)`` centre ``(2,)`` of cell ``(row, col)``, metres."""
        return np.array([self.origin[0] + (col + 0.5) * self.resolution, self.origin[1] + (row + 0.5) * self.resolution])

    def cell_of(self, x: float, y: float) -> tuple[int, int] | None:
        """``(row, col)`` of the cell holding ``(x, y)``, or None outside the map."""
        col = math.floor((x - self.origin[0]) / self.resolution)
        row = math.floor((y - self.origin[1]) / self.resolution)
        h, w = self.shape
        return (row, col) if 0 <= row < h and 0 <= col < w else None


def cell_capacity_for(cells: int, minimum: int = 1024) -> int:
    """Smallest power of two >= ``cells`` (and >= ``minimum``): maps up to it share one compiled step."""
    return edge_capacity_for(cells, minimum)


def _check_size(width, height) -> None:
    for name, v in (("info.width", width), ("info.height", height)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v <= 0:
            raise MapError(name, f"must be a whole number > 0, got {v!r}")
    if width * height > MAX_CELLS:
        raise MapError("info", f"{width} x {height} cells, at most {MAX_CELLS} are allowed")
