"""The ``plan_status`` document: what happened to one planning request, as JSON.

The engine's :class:`~sepso_planner.engine.status.PlanStatus` codes (0-4) are kept;
the node adds codes for requests it could not hand to the engine (10+) and
for its own life cycle (20+), like Nav2's numbered planner error codes.
Pure Python: tests and tools read it without ROS.
"""

from __future__ import annotations

import enum
import json
import math

from sepso_planner.engine.status import PlanResult, PlanStatus

SCHEMA = "sepso_planner/PlanStatus"
VERSION = 1


class NodeStatus(enum.IntEnum):
    """Outcomes decided by the node before or instead of planning."""

    NO_START = 10
    NO_GOAL = 11
    NO_OBSTACLES = 12
    WRONG_FRAME = 13
    INVALID_OBSTACLES = 14
    STALE_FRAME = 15
    REBUILDING = 16  # no engine built yet for this frame's edge count: one is being built
    TOO_MANY_EDGES = 17  # more obstacle edges than max_edges
    NO_ENGINE = 18  # the engine for this frame's edge count could not be built
    INVALID_POSE = 19  # a start or goal with a non-finite value was refused; the last good one stays
    WARMING_UP = 20
    READY = 21
    ENGINE_BUILT = 22  # an engine built on the worker thread is in use (or failed: see message)
    INACTIVE = 23  # configured (engines built) but not planning: after configure or deactivate
    UNCONFIGURED = 24  # no engines: after cleanup, or a configure that failed (the message says why)
    MAP_READY = 25  # a map was taken in and is used from the next frame on (intake_ms, cells)
    BAD_MAP = 26  # a map was refused (the message names the field); the last good one stays in use
    NO_MAP = 27  # use_map is on and no map has been taken in yet: the frame waits and is planned once one is
    SKIPPED = 28  # a good frame not planned: a newer one came before its turn (the newest frame wins)


def _finite_or_none(value: float) -> float | None:
    return value if math.isfinite(value) else None


def document(code: enum.IntEnum, stamp: tuple[int, int] | None, message: str = "", **fields) -> str:
    """A status document with ``code`` for the frame stamped ``stamp`` (sec, nanosec)."""
    doc = {
        "schema": SCHEMA,
        "version": VERSION,
        "status": code.name,
        "code": int(code),
        "message": message,
        "frame_stamp": None if stamp is None else {"sec": stamp[0], "nanosec": stamp[1]},
    }
    doc.update(fields)
    return json.dumps(doc, allow_nan=False)


def result_document(result: PlanResult, stamp: tuple[int, int], published: bool) -> str:
    """The document for an engine answer; ``published`` says whether a path went out on ``plan``."""
    return document(
        result.status,
        stamp,
        result.message,
        iterations=result.iterations,
        plan_time_ms=round(result.elapsed_s * 1e3, 3),
        length_m=_finite_or_none(result.length),
        collision_free=result.collision_free,
        truncated=result.truncated,
        stop_reason=result.stop_reason.value,
        predicted_contacts=result.predicted_contacts,
        path_published=published,
    )


def parse(text: str) -> dict:
    """Read a status document back (for tests, the demo and the sim's lockstep)."""
    doc = json.loads(text)
    if doc.get("schema") != SCHEMA:
        raise ValueError(f"not a {SCHEMA} document")
    return doc


def is_final(doc: dict) -> bool:
    """Whether the document closes a frame (a plan was made, refused or skipped), not a life-cycle or map notice."""
    return doc["code"] < NodeStatus.WARMING_UP or doc["code"] in (NodeStatus.NO_MAP, NodeStatus.SKIPPED)


def was_skipped(doc: dict) -> bool:
    """Whether the frame was closed without a plan because a newer one came first (``SKIPPED``)."""
    return doc.get("code") == NodeStatus.SKIPPED


def awaits_input(doc: dict) -> bool:
    """Whether the frame went unplanned only for want of an input that may still come (a map, a start, a goal).

    The node plans it once that input is in, if it is still the newest frame;
    a lockstep sim shows it again meanwhile, a recorder waits on.
    """
    return doc["code"] in (NodeStatus.NO_MAP, NodeStatus.NO_START, NodeStatus.NO_GOAL)


__all__ = ["NodeStatus", "PlanStatus", "document", "result_document", "parse", "is_final", "was_skipped", "awaits_input"]
