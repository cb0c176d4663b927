"""Per-group swarm hyper-parameters (the paper's G x 6 tables) and their YAML form.

A file looks like::

    sepso_hyperparams:
      version: 1
      metadata: {name: paper_sepso_path, source: "...", problem: path}
      groups:
        - {c1: 1.53, c2: 1.29, c3: 1.34, w_init: 0.48, w_end: 0.19, v_limit: 0.35}
        ...

``v_limit`` is a fraction of each dimension's search range: velocities are
clipped to ``±v_limit * (upper - lower)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np
import yaml

from .shipped import SOURCE_CONFIG, shipped_file

COLUMNS = ("c1", "c2", "c3", "w_init", "w_end", "v_limit")
SCHEMA_KEY = "sepso_hyperparams"
VERSION = 1

# Accepted range of each column (inclusive); the evolver searches inside these.
LIMITS = {
    "c1": (0.0, 4.0),
    "c2": (0.0, 4.0),
    "c3": (0.0, 4.0),
    "w_init": (0.0, 1.5),
    "w_end": (0.0, 1.5),
    "v_limit": (1e-3, 1.0),
}

SHIPPED_DIR = SOURCE_CONFIG / "hyperparams"


@dataclass(frozen=True)
class HyperParams:
    """A ``(G, 6)`` table: one row of ``COLUMNS`` per group, plus free-form metadata."""

    table: np.ndarray  # (G, 6) float64
    metadata: Mapping = field(default_factory=dict)

    def __post_init__(self):
        table = np.array(self.table, dtype=np.float64)
        if table.ndim != 2 or table.shape[1] != len(COLUMNS) or table.shape[0] < 1:
            raise ValueError(f"hyper-parameters: table must be (G, {len(COLUMNS)}), got {table.shape}")
        for g, row in enumerate(table):
            for name, value in zip(COLUMNS, row):
                _check_value(f"group {g + 1}: {name}", value)
        table.setflags(write=False)
        object.__setattr__(self, "table", table)
        object.__setattr__(self, "metadata", dict(self.metadata))

    @property
    def groups(self) -> int:
        return self.table.shape[0]

    def column(self, name: str) -> np.ndarray:
        """One column ``(G,)`` by name."""
        return self.table[:, COLUMNS.index(name)]

    @classmethod
    def from_rows(cls, rows: Sequence[Mapping], metadata: Mapping | None = None) -> "HyperParams":
        """Build from a list of ``{c1, c2, c3, w_init, w_end, v_limit}`` mappings."""
        table = []
        for g, row in enumerate(rows):
            if not isinstance(row, Mapping):
                raise ValueError(f"group {g + 1}: expected a mapping of {', '.join(COLUMNS)}")
            missing = [c for c in COLUMNS if c not in row]
            unknown = sorted(set(row) - set(COLUMNS))
            if missing:
                raise ValueError(f"group {g + 1}: missing {', '.join(missing)}")
            if unknown:
                raise ValueError(f"group {g + 1}: unknown key(s) {', '.join(unknown)}")
            table.append([_as_float(f"group {g + 1}: {c}", row[c]) for c in COLUMNS])
        return cls(np.array(table, dtype=np.float64).reshape(-1, len(COLUMNS)), metadata or {})

    def to_rows(self) -> list[dict]:
        """Rows as plain dictionaries (YAML-friendly floats)."""
        return [{c: float(v) for c, v in zip(COLUMNS, row)} for row in self.table]


def _as_float(where: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{where}: expected a number, got {value!r}")
    return float(value)


def _check_value(where: str, value: float) -> None:
    name = where.rsplit(": ", 1)[-1]
    lo, hi = LIMITS[name]
    if not math.isfinite(value):
        raise ValueError(f"{where}: non-finite value {value}")
    if not lo <= value <= hi:
        raise ValueError(f"{where}: {value} outside [{lo}, {hi}]")


def load(path: str | Path, expect_groups: int | None = None) -> HyperParams:
    """Read and validate a hyper-parameter YAML file.

    Raises ``ValueError`` naming the file and the problem, including a group
    count other than ``expect_groups`` when that is given.
    """
    path = Path(path)
    try:
        doc = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise ValueError(f"{path}: cannot read hyper-parameters: {exc}") from exc
    try:
        hp = _from_document(doc)
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from exc
    if expect_groups is not None and hp.groups != expect_groups:
        raise ValueError(
            f"{path}: has {hp.groups} groups but the planner is configured for {expect_groups}; "
            f"set groups: {hp.groups} or use a file with {expect_groups} groups"
        )
    return hp


def _from_document(doc) -> HyperParams:
    if not isinstance(doc, Mapping) or SCHEMA_KEY not in doc:
        raise ValueError(f"not a hyper-parameter file (no top-level '{SCHEMA_KEY}' key)")
    body = doc[SCHEMA_KEY]
    if not isinstance(body, Mapping):
        raise ValueError(f"'{SCHEMA_KEY}' must be a mapping")
    if body.get("version") != VERSION:
        raise ValueError(f"unsupported version {body.get('version')!r} (this package reads version {VERSION})")
    groups = body.get("groups")
    if not isinstance(groups, list) or not groups:
        raise ValueError("'groups' must be a non-empty list")
    metadata = body.get("metadata") or {}
    if not isinstance(metadata, Mapping):
        raise ValueError("'metadata' must be a mapping")
    return HyperParams.from_rows(groups, metadata)


def save(hp: HyperParams, path: str | Path) -> Path:
    """Write ``hp`` as a version-1 YAML file; returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    doc = {SCHEMA_KEY: {"version": VERSION, "metadata": dict(hp.metadata), "groups": hp.to_rows()}}
    path.write_text(yaml.safe_dump(doc, sort_keys=False, default_flow_style=None))
    return path


def shipped(name: str) -> Path:
    """Path of a hyper-parameter file shipped in ``config/hyperparams`` (source tree or install)."""
    return shipped_file("hyperparams", f"{name}.yaml", what="hyper-parameter set")
