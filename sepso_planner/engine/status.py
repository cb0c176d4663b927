"""Typed plan outcomes: the engine reports these, only the node maps them to messages."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import numpy as np


class StopReason(str, enum.Enum):
    """What ended a plan's iterations (the JSON status carries the value)."""

    AUTO_TRUNCATION = "auto_truncation"  # AT: the best fitness settled on a collision-free path
    TIME_BUDGET = "time_budget"  # a collision-free path was known and one more iteration would overrun the budget
    MAX_ITERATIONS = "max_iterations"  # the iteration budget was used up
    PLAN_TIME_LIMIT = "plan_time_limit"  # no collision-free path was found within max_plan_time_s
    NOT_RUN = "not_run"  # the request was refused before any iteration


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
    stop_reason: StopReason = StopReason.NOT_RUN
    predicted_contacts: int = 0  # Q_p of the answer (moving-obstacle prediction; 0 when it is off)
    elapsed_s: float = 0.0
    message: str = ""
    stages: dict = field(default_factory=dict)  # seconds per stage of the plan, in order (see Planner.plan)
    # the polish candidate the answer came from: 0 the best free particle, 1 + g group g's best; -1 not polished
    polished_from: int = -1

    @property
    def ok(self) -> bool:
        return self.status == PlanStatus.OK

    @property
    def truncated(self) -> bool:
        """Whether the iterations stopped before the iteration budget (AT or the time budget)."""
        return self.stop_reason in (StopReason.AUTO_TRUNCATION, StopReason.TIME_BUDGET)
