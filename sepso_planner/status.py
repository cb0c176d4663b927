"""Typed plan outcomes: the engine reports these, only the node maps them to messages."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import numpy as np


class PlanStatus(enum.IntEnum):
    """Why a plan is what it is (numbered, like Nav2's planner error codes)."""

    OK = 0
    NO_COLLISION_FREE_PATH = 1  # a best-effort path is returned, but it collides
    START_IN_COLLISION = 2
    GOAL_IN_COLLISION = 3
    OUT_OF_BOUNDS = 4  # start or goal outside the map bounds, or not finite


@dataclass(frozen=True)
class PlanResult:
    """One planning call's answer.

    ``waypoints`` is ``(W + 2, 2)`` in metres with start and goal at the ends,
    or ``(0, 2)`` when the request itself was rejected (collision or bounds).
    """

    status: PlanStatus
    waypoints: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    length: float = float("nan")
    fitness: float = float("nan")
    iterations: int = 0
    collision_free: bool = False
    truncated: bool = False
    predicted_contacts: int = 0  # Q_p of the answer (moving-obstacle prediction; 0 when it is off)
    elapsed_s: float = 0.0
    message: str = ""

    @property
    def ok(self) -> bool:
        return self.status == PlanStatus.OK
