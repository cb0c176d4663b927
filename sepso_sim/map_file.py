"""Map files in map_server's format: a YAML beside an image, read as map_server reads them.

The YAML's fields (``image``, ``resolution``, ``origin``, ``negate``,
``occupied_thresh``, ``free_thresh``, ``mode``) mean what Nav2's map_server
documents and does:

- a pixel's *shade* is the mean of its colour channels scaled to [0, 1]
  (in ``trinary`` mode an alpha channel joins the mean as its opacity);
- its occupancy is ``1 - shade``, or ``shade`` with ``negate``;
- ``trinary``: occupancy above ``occupied_thresh`` is 100, below
  ``free_thresh`` is 0, anything else unknown (-1);
- ``scale``: like trinary, except that a pixel that is not fully opaque is
  unknown and one between the thresholds gets
  ``rint((occ - free) / (occupied - free) * 100)``;
- ``raw``: the pixel value itself when it is 0-100, else unknown;
- the image's first row is the map's top: row 0 of the grid (the lowest y,
  at ``origin``) is the image's last row.

So a depot map saved by Nav2 reads its 205-grey cells (occupancy 0.196) as
free under ``free_thresh: 0.25``, exactly as map_server would; whether that
is what the map means is the map's business.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml
from PIL import Image

from sepso_planner.engine.grid_map import GridMap
from sepso_planner.engine.shipped import shipped_file

MODES = ("trinary", "scale", "raw")
FIELDS = ("image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh", "mode")


@dataclass(frozen=True)
class MapFile:
    """A map YAML's fields, checked; ``image`` is resolved against the YAML's folder."""

    path: Path
    image: Path
    resolution: float
    origin: tuple[float, float, float]  # x, y, yaw of the lower-left pixel's corner
    negate: bool
    occupied_thresh: float
    free_thresh: float
    mode: str = "trinary"


@dataclass(frozen=True)
class OccupancyValues:
    """What map_server would publish: row-major values (row 0 at ``origin``), -1 unknown, 0-100 occupancy."""

    values: np.ndarray  # (H * W,) int8
    width: int
    height: int
    resolution: float
    origin: tuple[float, float, float]

    def grid_map(self, occupied_threshold: int = 65, unknown_is_occupied: bool = True) -> GridMap:
        return GridMap.from_values(self.values, self.width, self.height, self.resolution, self.origin,
                                   occupied_threshold, unknown_is_occupied)


def load_map_yaml(path: str | Path) -> MapFile:
    """The checked fields of the map YAML at ``path``; ``ValueError`` names the file and the field."""
    path = Path(path)
    try:
        doc = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise ValueError(f"{path}: cannot read map YAML: {exc}") from exc
    try:
        return _parse(doc, path)
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from exc


def _parse(doc, path: Path) -> MapFile:
    if not isinstance(doc, dict):
        raise ValueError("expected a mapping of map fields")
    unknown = sorted(str(k) for k in doc if k not in FIELDS)
    if unknown:
        raise ValueError(f"unknown field {', '.join(unknown)} (allowed: {', '.join(FIELDS)})")
    for key in ("image", "resolution", "origin", "occupied_thresh", "free_thresh"):
        if key not in doc:
            raise ValueError(f"{key}: missing")
    if not isinstance(doc["image"], str) or not doc["image"]:
        raise ValueError("image: expected a file name")
    origin = doc["origin"]
    if not isinstance(origin, list) or len(origin) != 3:
        raise ValueError(f"origin: expected [x, y, yaw], got {origin!r}")
    numbers = {k: _number(doc[k], k) for k in ("resolution", "occupied_thresh", "free_thresh")}
    if numbers["resolution"] <= 0:
        raise ValueError(f"resolution: must be > 0, got {numbers['resolution']}")
    if not 0 <= numbers["free_thresh"] < numbers["occupied_thresh"] <= 1:
        raise ValueError(f"free_thresh and occupied_thresh: need 0 <= free < occupied <= 1, got "
                         f"{numbers['free_thresh']} and {numbers['occupied_thresh']}")
    negate = doc.get("negate", 0)
    if negate not in (0, 1, True, False):
        raise ValueError(f"negate: expected 0 or 1, got {negate!r}")
    mode = doc.get("mode", "trinary")
    if mode not in MODES:
        raise ValueError(f"mode: expected one of {', '.join(MODES)}, got {mode!r}")
    return MapFile(path, path.parent / doc["image"], numbers["resolution"],
                   tuple(_number(v, f"origin[{i}]") for i, v in enumerate(origin)), bool(negate),
                   numbers["occupied_thresh"], numbers["free_thresh"], mode)


def _number(value, field: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"{field}: expected a finite number, got {value!r}")
    return float(value)


def occupancy_values(map_file: MapFile) -> OccupancyValues:
    """The map's OccupancyGrid values, by map_server's rules (module docstring)."""
    try:
        with Image.open(map_file.image) as img:
            pixels = _channels(img, map_file.mode)
    except OSError as exc:
        raise ValueError(f"{map_file.path}: image {map_file.image}: {exc}") from exc
    colour, alpha = pixels  # (H, W, C) float in [0, 1], (H, W) or None
    shade = colour.mean(axis=2)
    occ = shade if map_file.negate else 1.0 - shade
    cells = np.full(shade.shape, -1, dtype=np.int16)
    if map_file.mode == "raw":
        value = np.rint(shade * 255)
        cells = np.where(value <= 100, value, -1).astype(np.int16)
    else:
        occupied, free = occ > map_file.occupied_thresh, occ < map_file.free_thresh
        if map_file.mode == "scale":
            between = np.rint((occ - map_file.free_thresh) / (map_file.occupied_thresh - map_file.free_thresh) * 100)
            cells = between.astype(np.int16)
        cells = np.where(occupied, 100, np.where(free, 0, cells))
        if map_file.mode == "scale" and alpha is not None:
            cells = np.where(alpha < 1.0, -1, cells)
    height, width = cells.shape
    values = np.flipud(cells).astype(np.int8).reshape(-1)  # the image's last row is the map's row 0
    return OccupancyValues(values, width, height, map_file.resolution, map_file.origin)


def _channels(img: Image.Image, mode: str) -> tuple[np.ndarray, np.ndarray | None]:
    """Colour channels ``(H, W, C)`` and alpha ``(H, W)`` in [0, 1]; in trinary mode alpha joins the colours."""
    has_alpha = img.mode in ("LA", "RGBA", "PA") or "transparency" in img.info
    rgba = np.asarray(img.convert("RGBA" if has_alpha else "RGB"), dtype=np.float64) / 255.0
    colour = rgba[..., :3]  # a grey pixel has three equal channels, as map_server reads it
    alpha = rgba[..., 3] if has_alpha else None
    if mode == "trinary" and alpha is not None:
        colour = np.concatenate([colour, alpha[..., None]], axis=2)
    return colour, alpha


def shipped_map(name: str) -> Path:
    """``config/maps/<name>.yaml`` from the source tree or the installed share directory."""
    return shipped_file("maps", f"{name}.yaml", what="map")
